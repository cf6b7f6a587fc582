#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/memory_budget.h>
#include <pcl_grasp_envelope/envelope/collision_map.h>

#include <pcl/exceptions.h>

#include <boost/crc.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "gripper_json.h"

namespace
{

constexpr char kMagic[8] = {'P', 'C', 'L', 'G', 'E', 'C', 'M', 'P'};
constexpr std::uint32_t kVersion = 2; // 2: optional approach footprints; version 1 files still load
constexpr double kTwoPi = 6.28318530717958647692;

// Stores the reason when asked for and returns false: isCompatible() is a check and logs nothing.
bool
setError (std::string* error, const std::string& reason)
{
  if (error)
    *error = reason;
  return false;
}

// Sets the message and returns false: readMap() reports nothing itself, load() logs once.
bool
setMessage (std::string& message, const std::string& text)
{
  message = text;
  return false;
}

std::string
hex64 (std::uint64_t v)
{
  char buf[24];
  std::snprintf (buf, sizeof (buf), "%016llx", static_cast<unsigned long long> (v));
  return buf;
}

// Axis-aligned bounds of a set of points, grown by margin.
Eigen::AlignedBox3f
boundsOf (const std::vector<Eigen::Vector3f>& pts, float margin)
{
  Eigen::AlignedBox3f b;
  for (const auto& p : pts)
    b.extend (p);
  b.min ().array () -= margin;
  b.max ().array () += margin;
  return b;
}

// One (key, posture, step) hit of the rasterization, before runs are formed.
struct RawEntry
{
  std::uint32_t key;
  std::uint16_t posture;
  std::uint16_t step;
  std::uint8_t lo;
  std::uint8_t hi;
  bool operator<(const RawEntry& o) const
  {
    if (key != o.key)
      return key < o.key;
    if (posture != o.posture)
      return posture < o.posture;
    return step < o.step;
  }
};

// Polar extent of an axis-aligned box (primitive frame): ring-radius range and, when the
// box does not contain the z axis, its angular span [lo, hi] (hi − lo < π).
struct PolarExtent
{
  float rho_min, rho_max;
  bool full_circle;
  double angle_lo, angle_hi;
};

PolarExtent
polarExtentOf (const Eigen::AlignedBox3f& b)
{
  PolarExtent e;
  const float cx = std::clamp (0.f, b.min ().x (), b.max ().x ());
  const float cy = std::clamp (0.f, b.min ().y (), b.max ().y ());
  e.rho_min = std::sqrt (cx * cx + cy * cy);
  e.rho_max = 0.f;
  for (int i = 0; i < 4; ++i)
  {
    const float x = (i & 1) ? b.max ().x () : b.min ().x ();
    const float y = (i & 2) ? b.max ().y () : b.min ().y ();
    e.rho_max = std::max (e.rho_max, std::sqrt (x * x + y * y));
  }
  e.full_circle = e.rho_min <= 0.f;
  if (!e.full_circle)
  {
    const double mid
      = std::atan2 (0.5 * (b.min ().y () + b.max ().y ()), 0.5 * (b.min ().x () + b.max ().x ()));
    e.angle_lo = e.angle_hi = 0.0;
    for (int i = 0; i < 4; ++i)
    {
      const double x = (i & 1) ? b.max ().x () : b.min ().x ();
      const double y = (i & 2) ? b.max ().y () : b.min ().y ();
      double rel = std::atan2 (y, x) - mid;
      rel -= kTwoPi * std::floor ((rel + M_PI) / kTwoPi);
      e.angle_lo = std::min (e.angle_lo, rel);
      e.angle_hi = std::max (e.angle_hi, rel);
    }
    e.angle_lo += mid;
    e.angle_hi += mid;
  }
  return e;
}

// Runs of consecutive steps per (key, posture), from sorted raw entries.
void
buildRuns (std::vector<RawEntry>& palm_raw, std::vector<RawEntry>& finger_raw, std::uint32_t key_count,
           std::vector<std::uint32_t>& palm_offsets, std::vector<pcl::CollisionMap::PalmRun>& palm_runs,
           std::vector<std::uint32_t>& finger_offsets, std::vector<pcl::CollisionMap::FingerRun>& finger_runs,
           std::vector<std::uint8_t>& opening_lo, std::vector<std::uint8_t>& opening_hi)
{
  std::sort (palm_raw.begin (), palm_raw.end ());
  std::sort (finger_raw.begin (), finger_raw.end ());
  palm_offsets.assign (key_count + 1, 0);
  finger_offsets.assign (key_count + 1, 0);
  for (std::size_t i = 0; i < palm_raw.size ();)
  {
    std::size_t j = i + 1;
    while (j < palm_raw.size () && palm_raw[j].key == palm_raw[i].key
           && palm_raw[j].posture == palm_raw[i].posture && palm_raw[j].step == palm_raw[j - 1].step + 1)
      ++j;
    palm_runs.push_back ({palm_raw[i].posture, palm_raw[j - 1].step, static_cast<std::uint16_t> (j - i)});
    ++palm_offsets[palm_raw[i].key + 1];
    i = j;
  }
  for (std::size_t i = 0; i < finger_raw.size ();)
  {
    std::size_t j = i + 1;
    while (j < finger_raw.size () && finger_raw[j].key == finger_raw[i].key
           && finger_raw[j].posture == finger_raw[i].posture
           && finger_raw[j].step == finger_raw[j - 1].step + 1)
      ++j;
    pcl::CollisionMap::FingerRun run;
    run.posture = finger_raw[i].posture;
    run.s_end = finger_raw[j - 1].step;
    run.length = static_cast<std::uint16_t> (j - i);
    run.reserved = 0;
    run.data = static_cast<std::uint32_t> (opening_lo.size ());
    // Ascending sample j = t − s: descending step s.
    for (std::size_t e = j; e-- > i;)
    {
      opening_lo.push_back (finger_raw[e].lo);
      opening_hi.push_back (finger_raw[e].hi);
    }
    finger_runs.push_back (run);
    ++finger_offsets[finger_raw[i].key + 1];
    i = j;
  }
  for (std::uint32_t k = 0; k < key_count; ++k)
  {
    palm_offsets[k + 1] += palm_offsets[k];
    finger_offsets[k + 1] += finger_offsets[k];
  }
}

template <typename T>
void
appendPod (std::string& out, const std::vector<T>& v)
{
  out.append (reinterpret_cast<const char*> (v.data ()), v.size () * sizeof (T));
}

template <typename T>
void
readPod (const char*& p, std::vector<T>& v, std::size_t n)
{
  v.resize (n);
  if (n > 0) // an empty table: data() may be null, which memcpy must not get
    std::memcpy (v.data (), p, n * sizeof (T));
  p += n * sizeof (T);
}

} // namespace

// ------------------------------------------------------------------ CollisionMap

void
pcl::CollisionMap::finalizeLookup ()
{
  inv_resolution_ = 1.f / resolution_;
  inv_step_ = 1.f / primitive_.getSymmetryStep ();
}

std::size_t
pcl::CollisionMap::getEntryCount () const
{
  std::size_t n = 0;
  for (const auto& r : palm_runs_)
    n += r.length;
  return n + opening_lo_.size ();
}

std::size_t
pcl::CollisionMap::getMemoryBytes () const
{
  return ring_bins_per_step_.size () * sizeof (std::uint16_t)
         + ring_key_base_.size () * sizeof (std::uint32_t)
         + (palm_offsets_.size () + finger_offsets_.size ()) * sizeof (std::uint32_t)
         + palm_runs_.size () * sizeof (PalmRun) + finger_runs_.size () * sizeof (FingerRun)
         + opening_lo_.size () + opening_hi_.size ()
         + (approach_palm_offsets_.size () + approach_finger_offsets_.size ()) * sizeof (std::uint32_t)
         + approach_palm_runs_.size () * sizeof (PalmRun) + approach_finger_runs_.size () * sizeof (FingerRun)
         + approach_opening_lo_.size () + approach_opening_hi_.size ();
}

bool
pcl::CollisionMap::isCompatible (const GripperModel& gripper, const GraspEnvelopePrimitive& primitive,
                                 float resolution, std::string* error) const
{
  if (empty ())
    return setError (error, "the collision map is empty (not built or loaded)");
  if (gripper.parameterHash () != gripper_.parameterHash ())
    return setError (error, "the collision map was built for another gripper: map '" + gripper_.getName ()
                              + "' (" + gripper_.signature () + "), requested '" + gripper.getName () + "' ("
                              + gripper.signature () + ")");
  if (!primitive.sameGrid (primitive_))
    return setError (error, "the collision map was built for another primitive: map "
                              + primitive_.getParameterSignature () + ", requested "
                              + primitive.getParameterSignature ());
  if (!(std::abs (resolution - resolution_) <= 1e-6f * std::max (1.f, resolution_)))
  {
    std::ostringstream s;
    s << "the collision map was built for another resolution: map " << resolution_ << " m, requested "
      << resolution << " m";
    return setError (error, s.str ());
  }
  return true;
}

bool
pcl::CollisionMap::save (const std::string& path, std::string* error) const
{
  if (empty ())
    return grasp_envelope::reportError (
      "pcl::CollisionMap::save", "the map is empty (not built or loaded); nothing written to " + path, error);
  nlohmann::ordered_json h;
  h["gripper"] = nlohmann::json::parse (gripper_.toJson (-1));
  h["gripper_hash"] = hex64 (gripper_.parameterHash ());
  nlohmann::ordered_json axes = nlohmann::json::array ();
  for (const auto& a : primitive_.getAxes ())
    axes.push_back (
      {{"name", a.name}, {"min", a.min}, {"max", a.max}, {"samples", a.samples}, {"wrap", a.wrap}});
  h["primitive"] = {
    {"type", primitive_.getTypeName ()}, {"axes", axes}, {"signature", primitive_.getParameterSignature ()}};
  h["resolution"] = resolution_;
  h["margin"] = margin_;
  h["z0"] = z0_;
  h["angle0"] = angle0_;
  h["rings"] = ring_count_;
  h["heights"] = height_count_;
  h["steps"] = steps_;
  h["postures"] = posture_count_;
  h["keys"] = key_count_;
  h["palm_runs"] = palm_runs_.size ();
  h["finger_runs"] = finger_runs_.size ();
  h["opening_entries"] = opening_lo_.size ();
  h["approach_standoff"] = approach_standoff_;
  h["approach_palm_runs"] = approach_palm_runs_.size ();
  h["approach_finger_runs"] = approach_finger_runs_.size ();
  h["approach_opening_entries"] = approach_opening_lo_.size ();
  const std::string header = h.dump ();

  std::string out (kMagic, sizeof (kMagic));
  const std::uint32_t version = kVersion, header_len = static_cast<std::uint32_t> (header.size ());
  out.append (reinterpret_cast<const char*> (&version), 4);
  out.append (reinterpret_cast<const char*> (&header_len), 4);
  out += header;
  appendPod (out, ring_bins_per_step_);
  appendPod (out, palm_offsets_);
  appendPod (out, finger_offsets_);
  appendPod (out, palm_runs_);
  appendPod (out, finger_runs_);
  appendPod (out, opening_lo_);
  appendPod (out, opening_hi_);
  appendPod (out, approach_palm_offsets_); // key_count + 1 entries each with approach footprints, else none
  appendPod (out, approach_finger_offsets_);
  appendPod (out, approach_palm_runs_);
  appendPod (out, approach_finger_runs_);
  appendPod (out, approach_opening_lo_);
  appendPod (out, approach_opening_hi_);
  boost::crc_32_type crc;
  crc.process_bytes (out.data (), out.size ());
  const std::uint32_t checksum = crc.checksum ();
  out.append (reinterpret_cast<const char*> (&checksum), 4);

  // Through a temporary beside the file: a failed write (full disk) leaves the old file.
  std::string why;
  if (!grasp_envelope::writeFileAtomically (path, out, &why))
    return grasp_envelope::reportError ("pcl::CollisionMap::save", "cannot write " + path + ": " + why,
                                        error);
  return true;
}

bool
pcl::CollisionMap::readMap (const std::string& path, CollisionMap& m, std::string& message)
{
  // A directory opens as a stream whose size reads as 2^63 (std::length_error below).
  if (std::filesystem::is_directory (path))
    return setMessage (message, path + " is a directory, not a collision map file");
  std::ifstream f (path, std::ios::binary | std::ios::ate);
  if (!f)
    return setMessage (message, "cannot open collision map " + path);
  const std::streamoff size = f.tellg ();
  if (size < 16)
    return setMessage (message,
                       path + " is truncated: " + std::to_string (size) + " bytes, not a collision map");
  std::string data (static_cast<std::size_t> (size), '\0');
  f.seekg (0);
  f.read (data.data (), size);
  if (!f)
    return setMessage (message, "cannot read collision map " + path);
  if (std::memcmp (data.data (), kMagic, sizeof (kMagic)) != 0)
    return setMessage (message, path + " is not a collision map (bad magic)");
  std::uint32_t version, header_len;
  std::memcpy (&version, data.data () + 8, 4);
  std::memcpy (&header_len, data.data () + 12, 4);
  if (version != 1 && version != kVersion)
    return setMessage (message, path + " has collision map format version " + std::to_string (version)
                                  + ", this library reads versions 1 and " + std::to_string (kVersion));
  if (16ull + header_len + 4ull > static_cast<unsigned long long> (size))
    return setMessage (message, path + " is truncated (header of " + std::to_string (header_len)
                                  + " bytes does not fit in " + std::to_string (size) + " bytes)");
  std::uint64_t palm_runs = 0, finger_runs = 0, opening_entries = 0;
  std::uint64_t approach_palm_runs = 0, approach_finger_runs = 0, approach_entries = 0;
  try
  {
    const nlohmann::json h = nlohmann::json::parse (data.begin () + 16, data.begin () + 16 + header_len);
    std::string reason;
    if (!grasp_envelope::detail::parseGripperJson (h.at ("gripper").dump (), m.gripper_, reason))
      return setMessage (message, path + " is corrupted: " + reason);
    PrimitiveShape type;
    if (!parsePrimitiveShape (h.at ("primitive").at ("type").get<std::string> (), type))
      return setMessage (message, path + " is corrupted: unknown primitive type");
    m.primitive_ = GraspEnvelopePrimitive (type);
    const auto& axes = h.at ("primitive").at ("axes");
    if (!axes.is_array () || axes.size () != 3)
      return setMessage (message, path + " is corrupted: primitive needs 3 axes");
    for (int d = 0; d < 3; ++d)
      m.primitive_.setAxis (
        d, GraspEnvelopeAxis (axes[d].at ("name").get<std::string> (), axes[d].at ("min").get<float> (),
                              axes[d].at ("max").get<float> (), axes[d].at ("samples").get<int> (),
                              axes[d].at ("wrap").get<bool> ()));
    m.resolution_ = h.at ("resolution").get<float> ();
    m.margin_ = h.at ("margin").get<float> ();
    m.z0_ = h.at ("z0").get<float> ();
    m.angle0_ = h.at ("angle0").get<float> ();
    m.ring_count_ = h.at ("rings").get<int> ();
    m.height_count_ = h.at ("heights").get<int> ();
    m.steps_ = h.at ("steps").get<int> ();
    m.posture_count_ = h.at ("postures").get<int> ();
    m.key_count_ = h.at ("keys").get<std::uint32_t> ();
    palm_runs = h.at ("palm_runs").get<std::uint64_t> ();
    finger_runs = h.at ("finger_runs").get<std::uint64_t> ();
    opening_entries = h.at ("opening_entries").get<std::uint64_t> ();
    if (version >= 2)
    {
      m.approach_standoff_ = h.at ("approach_standoff").get<float> ();
      approach_palm_runs = h.at ("approach_palm_runs").get<std::uint64_t> ();
      approach_finger_runs = h.at ("approach_finger_runs").get<std::uint64_t> ();
      approach_entries = h.at ("approach_opening_entries").get<std::uint64_t> ();
    }
  }
  catch (const std::exception& e)
  {
    return setMessage (message, path + " has a corrupted header: " + e.what ());
  }
  const auto dims = m.primitive_.getDimensions ();
  // Values a precomputation can produce (a crafted file with a valid CRC can hold anything).
  if (!(m.resolution_ >= 1e-5f && m.resolution_ <= 1.f))
    return setMessage (message, path + " is corrupted: resolution " + std::to_string (m.resolution_)
                                  + " m outside [1e-5, 1] m");
  if (!(m.margin_ >= 0.f && m.margin_ <= 4.f * m.resolution_ + 1e-3f))
    return setMessage (message, path + " is corrupted: margin " + std::to_string (m.margin_)
                                  + " m is not within [0, 4 x resolution]");
  if (!(std::abs (m.z0_) <= 100.f) || !std::isfinite (m.angle0_))
    return setMessage (message, path + " is corrupted: z0 or angle0 out of range");
  if (!m.gripper_.isValid (&message))
    return setMessage (message, path + " is corrupted: its gripper is invalid: " + message);
  if (!(m.resolution_ > 0.f) || !std::isfinite (m.z0_) || m.ring_count_ <= 0 || m.ring_count_ > 1000000
      || m.height_count_ <= 0 || m.height_count_ > 1000000 || m.steps_ != dims[1]
      || m.posture_count_ != dims[0] * dims[2] || m.key_count_ == 0 || palm_runs > (1ull << 32)
      || finger_runs > (1ull << 32) || opening_entries > (1ull << 32) || !std::isfinite (m.approach_standoff_)
      || m.approach_standoff_ < 0.f || approach_palm_runs > (1ull << 32)
      || approach_finger_runs > (1ull << 32) || approach_entries > (1ull << 32)
      || (m.approach_standoff_ == 0.f && (approach_palm_runs | approach_finger_runs | approach_entries) != 0))
    return setMessage (message, path + " has a corrupted header (inconsistent sizes)");
  const bool approach = m.approach_standoff_ > 0.f;
  const unsigned long long expected
    = 16ull + header_len + 2ull * m.ring_count_ + 2ull * 4ull * (m.key_count_ + 1ull)
      + palm_runs * sizeof (PalmRun) + finger_runs * sizeof (FingerRun) + 2ull * opening_entries + 4ull
      + (approach ? 2ull * 4ull * (m.key_count_ + 1ull) : 0ull) + approach_palm_runs * sizeof (PalmRun)
      + approach_finger_runs * sizeof (FingerRun) + 2ull * approach_entries;
  if (static_cast<unsigned long long> (size) < expected)
    return setMessage (message, path + " is truncated: " + std::to_string (size)
                                  + " bytes, the header declares " + std::to_string (expected));
  if (static_cast<unsigned long long> (size) > expected)
    return setMessage (message, path + " is corrupted: " + std::to_string (size - expected)
                                  + " bytes beyond the declared end");
  boost::crc_32_type crc;
  crc.process_bytes (data.data (), data.size () - 4);
  std::uint32_t stored;
  std::memcpy (&stored, data.data () + data.size () - 4, 4);
  if (crc.checksum () != stored)
    return setMessage (message, path + " is corrupted (CRC-32 mismatch)");

  const char* p = data.data () + 16 + header_len;
  readPod (p, m.ring_bins_per_step_, m.ring_count_);
  readPod (p, m.palm_offsets_, m.key_count_ + 1);
  readPod (p, m.finger_offsets_, m.key_count_ + 1);
  readPod (p, m.palm_runs_, palm_runs);
  readPod (p, m.finger_runs_, finger_runs);
  readPod (p, m.opening_lo_, opening_entries);
  readPod (p, m.opening_hi_, opening_entries);
  readPod (p, m.approach_palm_offsets_, approach ? m.key_count_ + 1 : 0);
  readPod (p, m.approach_finger_offsets_, approach ? m.key_count_ + 1 : 0);
  readPod (p, m.approach_palm_runs_, approach_palm_runs);
  readPod (p, m.approach_finger_runs_, approach_finger_runs);
  readPod (p, m.approach_opening_lo_, approach_entries);
  readPod (p, m.approach_opening_hi_, approach_entries);

  // The CRC guards against accidents; these checks keep a crafted file from indexing out of
  // bounds.
  m.ring_key_base_.resize (m.ring_count_);
  std::uint64_t keys = 0;
  for (int r = 0; r < m.ring_count_; ++r)
  {
    if (m.ring_bins_per_step_[r] == 0)
      return setMessage (message, path + " is corrupted: ring with 0 bins");
    m.ring_key_base_[r] = static_cast<std::uint32_t> (keys);
    keys += static_cast<std::uint64_t> (m.height_count_) * m.ring_bins_per_step_[r];
  }
  if (keys != m.key_count_ || m.palm_offsets_.front () != 0 || m.finger_offsets_.front () != 0
      || m.palm_offsets_.back () != palm_runs || m.finger_offsets_.back () != finger_runs)
    return setMessage (message, path + " is corrupted: key tables inconsistent");
  for (std::uint32_t k = 0; k < m.key_count_; ++k)
    if (m.palm_offsets_[k] > m.palm_offsets_[k + 1] || m.finger_offsets_[k] > m.finger_offsets_[k + 1])
      return setMessage (message, path + " is corrupted: key offsets not monotone");
  for (const auto& r : m.palm_runs_)
    if (r.posture >= m.posture_count_ || r.s_end >= m.steps_ || r.length == 0 || r.length > m.steps_)
      return setMessage (message, path + " is corrupted: palm run out of range");
  for (const auto& r : m.finger_runs_)
    if (r.posture >= m.posture_count_ || r.s_end >= m.steps_ || r.length == 0 || r.length > m.steps_
        || static_cast<std::uint64_t> (r.data) + r.length > opening_entries)
      return setMessage (message, path + " is corrupted: finger run out of range");
  if (approach)
  {
    if (m.approach_palm_offsets_.front () != 0 || m.approach_finger_offsets_.front () != 0
        || m.approach_palm_offsets_.back () != approach_palm_runs
        || m.approach_finger_offsets_.back () != approach_finger_runs)
      return setMessage (message, path + " is corrupted: approach key tables inconsistent");
    for (std::uint32_t k = 0; k < m.key_count_; ++k)
      if (m.approach_palm_offsets_[k] > m.approach_palm_offsets_[k + 1]
          || m.approach_finger_offsets_[k] > m.approach_finger_offsets_[k + 1])
        return setMessage (message, path + " is corrupted: approach key offsets not monotone");
    for (const auto& r : m.approach_palm_runs_)
      if (r.posture >= m.posture_count_ || r.s_end >= m.steps_ || r.length == 0 || r.length > m.steps_)
        return setMessage (message, path + " is corrupted: approach palm run out of range");
    for (const auto& r : m.approach_finger_runs_)
      if (r.posture >= m.posture_count_ || r.s_end >= m.steps_ || r.length == 0 || r.length > m.steps_
          || static_cast<std::uint64_t> (r.data) + r.length > approach_entries)
        return setMessage (message, path + " is corrupted: approach finger run out of range");
  }
  m.finalizeLookup ();
  return true;
}

bool
pcl::CollisionMap::load (const std::string& path)
{
  CollisionMap m;
  std::string message;
  if (!readMap (path, m, message))
    return grasp_envelope::reportError ("pcl::CollisionMap::load", message, &last_error_);
  *this = std::move (m);
  return true;
}

bool
pcl::CollisionMap::load (const std::string& path, const GripperModel& gripper,
                         const GraspEnvelopePrimitive& primitive, float resolution)
{
  CollisionMap m;
  std::string message;
  if (!readMap (path, m, message))
    return grasp_envelope::reportError ("pcl::CollisionMap::load", message, &last_error_);
  std::string reason;
  if (!m.isCompatible (gripper, primitive, resolution, &reason))
    return grasp_envelope::reportError ("pcl::CollisionMap::load", path + ": " + reason, &last_error_);
  *this = std::move (m);
  return true;
}

// --------------------------------------------------------- CollisionMapPrecompute

bool
pcl::CollisionMapPrecompute::compute (CollisionMap& map)
{
  last_error_.clear ();
  auto fail = [this] (const std::string& message)
  { return grasp_envelope::reportError ("pcl::CollisionMapPrecompute::compute", message, &last_error_); };
  std::string reason;
  if (!gripper_.isValid (&reason))
    return fail ("invalid gripper: " + reason);
  if (!(std::isfinite (resolution_) && resolution_ > 0.f))
  {
    std::ostringstream s;
    s << "the resolution must be positive and finite (got " << resolution_ << " m)";
    return fail (s.str ());
  }
  if (!(std::isfinite (approach_standoff_) && approach_standoff_ >= 0.f))
  {
    std::ostringstream s;
    s << "the approach stand-off must be finite and >= 0 (got " << approach_standoff_ << " m)";
    return fail (s.str ());
  }
  if (!primitive_.hasFullRotationalSymmetry ())
    return fail ("the primitive's angular axis must wrap the full circle: the map stores one angular slice "
                 "and rotates it");
  const auto dims = primitive_.getDimensions ();
  if (dims[1] > 65535 || dims[0] * dims[2] > 65535)
    return fail ("grid " + std::to_string (dims[0]) + " x " + std::to_string (dims[1]) + " x "
                 + std::to_string (dims[2])
                 + " too large (at most 65535 angular steps and 65535 postures per slice)");
  const float res = resolution_;
  const float margin = std::sqrt (3.f) * res + 1e-5f;
  const double step = primitive_.getSymmetryStep ();
  const int steps = dims[1];
  const int postures = dims[0] * dims[2];
  const float q_open = gripper_.getOpeningMax ();

  // Solids of every slice posture in the primitive frame, and their bounds.
  const int sweep_steps = 64;
  const float corner_radius
    = std::sqrt (gripper_.getFingerLength () * gripper_.getFingerLength ()
                 + 0.25f * gripper_.getFingerThickness () * gripper_.getFingerThickness ());
  const float sagitta = corner_radius * (1.f - std::cos (0.5f * q_open / sweep_steps));
  std::vector<Eigen::Isometry3f> poses (postures);
  std::vector<Eigen::AlignedBox3f> palm_bounds (postures), finger_bounds (postures);
  std::vector<Eigen::AlignedBox3f> approach_palm_bounds (postures), approach_finger_bounds (postures);
  const float standoff = approach_standoff_;
  const bool approach = standoff > 0.f;
  // The approach sweep, sampled: gripper offsets s·z, s = 0 … standoff, at most R apart; each
  // sample's solid is grown by half the spacing, so the union covers the continuous sweep.
  const int sweep_samples = approach ? static_cast<int> (std::ceil (standoff / res)) + 1 : 0;
  const float sweep_spacing = approach ? standoff / (sweep_samples - 1) : 0.f;
  const float sweep_margin = margin + 0.5f * sweep_spacing;
  Eigen::AlignedBox3f all;
  for (int i = 0; i < dims[0]; ++i)
    for (int k = 0; k < dims[2]; ++k)
    {
      const int p = i * dims[2] + k;
      poses[p] = primitive_.samplePose (GraspEnvelopePrimitive::Index{i, 0, k});
      palm_bounds[p] = boundsOf (gripper_.palmBox ().transformed (poses[p]).corners (), margin);
      std::vector<Eigen::Vector3f> pts;
      for (int side : {1, -1})
        for (int s = 0; s <= sweep_steps; ++s)
          for (const auto& c :
               gripper_.fingerBox (side, q_open * s / sweep_steps).transformed (poses[p]).corners ())
            pts.push_back (c);
      finger_bounds[p] = boundsOf (pts, margin + sagitta);
      all.extend (palm_bounds[p]);
      all.extend (finger_bounds[p]);
      if (approach)
      {
        const Eigen::Vector3f back = -standoff * poses[p].linear ().col (2);
        std::vector<Eigen::Vector3f> palm_pts = gripper_.palmBox ().transformed (poses[p]).corners ();
        const std::size_t n_palm = palm_pts.size (), n_finger = pts.size ();
        for (std::size_t i = 0; i < n_palm; ++i)
          palm_pts.push_back (palm_pts[i] + back);
        for (std::size_t i = 0; i < n_finger; ++i)
          pts.push_back (pts[i] + back);
        approach_palm_bounds[p] = boundsOf (palm_pts, sweep_margin);
        approach_finger_bounds[p] = boundsOf (pts, sweep_margin + sagitta);
        all.extend (approach_palm_bounds[p]);
        all.extend (approach_finger_bounds[p]);
      }
    }

  // The rasterization visits every cell of every posture's palm and finger bounds and keeps an
  // entry per occupied (cell, step): estimated from the bounds before anything is allocated.
  double cells = 0.0;
  for (int p = 0; p < postures; ++p)
    for (const Eigen::AlignedBox3f* b : {&palm_bounds[p], &finger_bounds[p]})
    {
      const Eigen::Vector3d size = b->sizes ().cast<double> () / res + Eigen::Vector3d::Ones ();
      cells += size.x () * size.y () * size.z ();
    }
  if (!grasp_envelope::checkMemoryEstimate (
        cells * sizeof (RawEntry), memory_budget_,
        "precomputing the collision map at " + std::to_string (res) + " m for this gripper ("
          + std::to_string (static_cast<double> (cells)) + " posture cells)",
        "--memory-budget-mb", &last_error_))
    return false;

  CollisionMap m;
  m.gripper_ = gripper_;
  m.primitive_ = primitive_;
  m.primitive_.setPose (Eigen::Isometry3f::Identity ());
  m.resolution_ = res;
  m.margin_ = margin;
  m.angle0_ = primitive_.getAxis (1).min;
  m.steps_ = steps;
  m.posture_count_ = postures;
  const PolarExtent whole = polarExtentOf (all);
  m.ring_count_ = static_cast<int> (std::ceil (whole.rho_max / res)) + 1;
  m.z0_ = std::floor (all.min ().z () / res) * res;
  m.height_count_ = static_cast<int> (std::ceil ((all.max ().z () - m.z0_) / res)) + 1;
  m.ring_bins_per_step_.resize (m.ring_count_);
  m.ring_key_base_.resize (m.ring_count_);
  std::uint64_t keys = 0;
  for (int r = 0; r < m.ring_count_; ++r)
  {
    // Ring r's outer arc per bin, (r + 1)·R·Δ / k, stays ≤ R.
    const int k = std::max (1, static_cast<int> (std::ceil ((r + 1) * step - 1e-9)));
    m.ring_bins_per_step_[r] = static_cast<std::uint16_t> (k);
    m.ring_key_base_[r] = static_cast<std::uint32_t> (keys);
    keys += static_cast<std::uint64_t> (m.height_count_) * k;
  }
  if (keys >= std::numeric_limits<std::uint32_t>::max () / 2)
  {
    std::ostringstream s;
    s << "resolution " << res << " m is too fine for this primitive (" << keys << " keys)";
    return fail (s.str ());
  }
  m.key_count_ = static_cast<std::uint32_t> (keys);

  // The bin centres of every ring, shared by all postures: (x, y) of angular bin a of ring r at
  // bin_xy[bin_base[r] + a] (the same float values the loop below computed per posture).
  std::vector<std::size_t> bin_base (m.ring_count_ + 1, 0);
  for (int r = 0; r < m.ring_count_; ++r)
    bin_base[r + 1] = bin_base[r] + static_cast<std::size_t> (m.ring_bins_per_step_[r]) * steps;
  std::vector<Eigen::Vector2f> bin_xy (bin_base.back ());
  for (int r = 0; r < m.ring_count_; ++r)
  {
    const int k = m.ring_bins_per_step_[r];
    const int bins = k * steps;
    const double bin_angle = step / k;
    const float rho_c = (r + 0.5f) * res;
    for (int a = 0; a < bins; ++a)
    {
      const double theta = m.angle0_ + (a + 0.5) * bin_angle;
      bin_xy[bin_base[r] + a] = Eigen::Vector2f (static_cast<float> (rho_c * std::cos (theta)),
                                                 static_cast<float> (rho_c * std::sin (theta)));
    }
  }

  // The postures are independent: each worker rasterizes every T-th posture into its own
  // entries; the entries are sorted into runs afterwards, so the map does not depend on the
  // number of threads.
  struct Raw
  {
    std::vector<RawEntry> palm, finger, approach_palm, approach_finger;
  };
  const int threads = std::max (
    1, std::min (postures, num_threads_ > 0
                             ? num_threads_
                             : static_cast<int> (std::max (1u, std::thread::hardware_concurrency ()))));
  std::vector<Raw> raws (threads);
  std::mutex progress_mutex;
  int done = 0;
  // The palm swept back by the stand-off: the palm box lengthened along −z.
  OrientedBox swept_palm = gripper_.palmBox ();
  swept_palm.center.z () -= 0.5f * standoff;
  swept_palm.half_extents.z () += 0.5f * standoff;
  // A necessary condition for a finger box grown by the margin to cover a point at some
  // opening: the point lies within the rectangle's farthest corner distance of a finger's
  // pivot in the (y, z) plane (with a little slack for rounding).
  const double reach_along = gripper_.getFingerLength () + margin,
               reach_across = 0.5 * gripper_.getFingerThickness () + margin;
  const double reach2 = (reach_along * reach_along + reach_across * reach_across) * 1.0001 + 1e-12;
  const double pivot = gripper_.getFingerBaseOffset ();
  auto inFingerReach = [&] (const Eigen::Vector3f& g)
  {
    const double z2 = static_cast<double> (g.z ()) * g.z ();
    const double y1 = g.y () - pivot, y2 = -g.y () - pivot;
    return y1 * y1 + z2 <= reach2 || y2 * y2 + z2 <= reach2;
  };
  auto rasterize = [&] (int p, Raw& out)
  {
    std::vector<RawEntry>&palm_raw = out.palm, &finger_raw = out.finger,
    &approach_palm_raw = out.approach_palm, &approach_finger_raw = out.approach_finger;
    std::vector<OpeningInterval> intervals;
    const Eigen::Isometry3f to_gripper = poses[p].inverse ();
    for (int part = 0; part < (approach ? 4 : 2); ++part)
    {
      const Eigen::AlignedBox3f& b = part == 0   ? palm_bounds[p]
                                     : part == 1 ? finger_bounds[p]
                                     : part == 2 ? approach_palm_bounds[p]
                                                 : approach_finger_bounds[p];
      const PolarExtent e = polarExtentOf (b);
      const int r_lo = std::max (0, static_cast<int> (std::floor (e.rho_min / res)));
      const int r_hi = std::min (m.ring_count_ - 1, static_cast<int> (std::floor (e.rho_max / res)));
      const int z_lo = std::max (0, static_cast<int> (std::floor ((b.min ().z () - m.z0_) / res)));
      const int z_hi
        = std::min (m.height_count_ - 1, static_cast<int> (std::floor ((b.max ().z () - m.z0_) / res)));
      for (int r = r_lo; r <= r_hi; ++r)
      {
        const int k = m.ring_bins_per_step_[r];
        const int bins = k * steps;
        const double bin_angle = step / k;
        long a_lo = 0, a_hi = bins - 1;
        if (!e.full_circle)
        {
          a_lo = static_cast<long> (std::floor ((e.angle_lo - m.angle0_) / bin_angle));
          a_hi = static_cast<long> (std::floor ((e.angle_hi - m.angle0_) / bin_angle));
          if (a_hi - a_lo >= bins)
          {
            a_lo = 0;
            a_hi = bins - 1;
          }
        }
        for (long a = a_lo; a <= a_hi; ++a)
        {
          long am = a % bins;
          if (am < 0)
            am += bins;
          float cx, cy;
          if (a == am)
          {
            cx = bin_xy[bin_base[r] + am].x ();
            cy = bin_xy[bin_base[r] + am].y ();
          }
          else
          {
            // outside [0, bins): the centre of the unwrapped angle, as the table's entries are
            const double theta = m.angle0_ + (a + 0.5) * bin_angle;
            cx = static_cast<float> ((r + 0.5f) * res * std::cos (theta));
            cy = static_cast<float> ((r + 0.5f) * res * std::sin (theta));
          }
          const std::uint16_t s = static_cast<std::uint16_t> (am / k);
          const int residue = static_cast<int> (am % k);
          for (int z = z_lo; z <= z_hi; ++z)
          {
            const Eigen::Vector3f c (cx, cy, m.z0_ + (z + 0.5f) * res);
            const Eigen::Vector3f g = to_gripper * c;
            const std::uint32_t key = m.ring_key_base_[r] + static_cast<std::uint32_t> (z * k + residue);
            if (part == 0)
            {
              if (gripper_.palmContains (g, margin))
                palm_raw.push_back ({key, static_cast<std::uint16_t> (p), s, 0, 0});
            }
            else if (part == 2)
            {
              if (swept_palm.contains (g, margin))
                approach_palm_raw.push_back ({key, static_cast<std::uint16_t> (p), s, 0, 0});
            }
            else if (part == 3)
            {
              // the gripper backed off by o along its z sees the point at g + o·z
              float lo_q = std::numeric_limits<float>::infinity (), hi_q = -lo_q;
              if (std::abs (g.x ()) <= 0.5f * gripper_.getFingerWidth () + sweep_margin)
                for (int o = 0; o < sweep_samples; ++o)
                {
                  const Eigen::Vector3f go (g.x (), g.y (), g.z () + o * sweep_spacing);
                  if (gripper_.fingerCoverIntervals (go, sweep_margin, intervals) > 0)
                  {
                    lo_q = std::min (lo_q, intervals.front ().lo);
                    hi_q = std::max (hi_q, intervals.back ().hi);
                  }
                }
              if (lo_q <= hi_q)
              {
                const int lo = std::clamp (
                  static_cast<int> (std::floor (lo_q / q_open * CollisionMap::kOpeningLevels)), 0, 255);
                const int hi = std::clamp (
                  static_cast<int> (std::ceil (hi_q / q_open * CollisionMap::kOpeningLevels)), 0, 255);
                approach_finger_raw.push_back ({key, static_cast<std::uint16_t> (p), s,
                                                static_cast<std::uint8_t> (lo),
                                                static_cast<std::uint8_t> (hi)});
              }
            }
            else
            {
              OpeningInterval hull;
              if (std::abs (g.x ()) <= 0.5f * gripper_.getFingerWidth () + margin && inFingerReach (g)
                  && gripper_.fingerCoverHull (g, margin, hull))
              {
                // Outward rounding keeps the quantized interval a superset.
                const int lo = std::clamp (
                  static_cast<int> (std::floor (hull.lo / q_open * CollisionMap::kOpeningLevels)), 0, 255);
                const int hi = std::clamp (
                  static_cast<int> (std::ceil (hull.hi / q_open * CollisionMap::kOpeningLevels)), 0, 255);
                finger_raw.push_back ({key, static_cast<std::uint16_t> (p), s, static_cast<std::uint8_t> (lo),
                                       static_cast<std::uint8_t> (hi)});
              }
            }
          }
        }
      }
    }
  };
  // The cancel callback and the progress callback are called under one lock (they need not be
  // thread-safe); a cancel request stops every worker after its current posture.
  std::atomic<bool> cancelled{false};
  auto worker = [&] (int tid)
  {
    for (int p = tid; p < postures && !cancelled.load (std::memory_order_relaxed); p += threads)
    {
      rasterize (p, raws[tid]);
      std::lock_guard<std::mutex> lock (progress_mutex);
      if (cancelled)
        break; // another worker was told to stop: neither callback is asked again
      if (progress_)
        progress_ (++done, postures);
      if (grasp_envelope::cancelRequested (cancel_))
        cancelled = true;
    }
  };
  if (threads == 1)
    worker (0);
  else
  {
    std::vector<std::thread> pool;
    for (int tid = 1; tid < threads; ++tid)
      pool.emplace_back (worker, tid);
    worker (0);
    for (auto& t : pool)
      t.join ();
  }
  if (cancelled)
    return fail (grasp_envelope::kCancelledMessage);
  std::vector<RawEntry> palm_raw, finger_raw, approach_palm_raw, approach_finger_raw;
  auto gather = [&] (std::vector<RawEntry> Raw::*part, std::vector<RawEntry>& all_entries)
  {
    std::size_t n = 0;
    for (const Raw& r : raws)
      n += (r.*part).size ();
    all_entries.reserve (n);
    for (Raw& r : raws)
    {
      all_entries.insert (all_entries.end (), (r.*part).begin (), (r.*part).end ());
      std::vector<RawEntry> ().swap (r.*part);
    }
  };
  gather (&Raw::palm, palm_raw);
  gather (&Raw::finger, finger_raw);
  gather (&Raw::approach_palm, approach_palm_raw);
  gather (&Raw::approach_finger, approach_finger_raw);
  if (finger_raw.size () >= std::numeric_limits<std::uint32_t>::max ())
    return fail ("too many finger entries (" + std::to_string (finger_raw.size ()) + ")");

  if (approach_finger_raw.size () >= std::numeric_limits<std::uint32_t>::max ())
    return fail ("too many approach finger entries (" + std::to_string (approach_finger_raw.size ()) + ")");
  buildRuns (palm_raw, finger_raw, m.key_count_, m.palm_offsets_, m.palm_runs_, m.finger_offsets_,
             m.finger_runs_, m.opening_lo_, m.opening_hi_);
  if (approach)
  {
    m.approach_standoff_ = standoff;
    buildRuns (approach_palm_raw, approach_finger_raw, m.key_count_, m.approach_palm_offsets_,
               m.approach_palm_runs_, m.approach_finger_offsets_, m.approach_finger_runs_,
               m.approach_opening_lo_, m.approach_opening_hi_);
  }
  m.finalizeLookup ();
  map = std::move (m);
  return true;
}
