#pragma once

#include <pcl_grasp_envelope/common/cancellation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Offline collision map of a grasp envelope primitive (paper Sec. III-B): for every
 * cell near the primitive, which samples' palm or fingers occupy it, and at which openings.
 *
 * Layout (docs/architecture.md, "Collision map"). The primitive is symmetric about its z axis: the
 * sample (i, j, k) is the sample (i, 0, k) rotated by j angular steps Δ. The map therefore
 * stores the footprints of one angular slice only (n0 × n2 "postures"), rasterized into a
 * polar grid in the primitive frame: ring ρ ∈ [r·R, (r+1)·R), height z ∈ [z0 + z·R,
 * z0 + (z+1)·R), and in ring r, k_r angular bins per step Δ, so that bins are at most
 * R × R × R. Rotating the scene by one step shifts bin indices by k_r: a scene cell whose
 * centre falls in angular bin a = k_r·t + res of ring r meets sample j of a posture iff the
 * slice footprint lists a bin with the same residue res at step s with j = t − s (mod n1).
 *
 * Entries are grouped per key (ring, height, residue) into runs of consecutive steps s of
 * one posture: a palm run marks samples j ∈ [t − s_end, t − s_end + length) as hit; a finger
 * run carries per-sample opening intervals [a, b] (quantized to 255 levels over
 * [0, q_open], rounded outwards).
 *
 * Conservative: a posture is listed in a bin when its solid (palm box; finger box at some
 * opening in [a, b]) comes within getMargin() = √3·R of the bin centre — the bin's
 * circumradius plus the circumradius of any scene cell of size R whose centre lies in the bin,
 * in whatever orientation the primitive is placed.
 *
 * A map is immutable once built or loaded; many estimators may share one const map (all
 * const members are safe to call concurrently). The file format is docs/collision_map_format.md.
 *
 * \code
 * pcl::CollisionMap map;
 * if (!map.load ("cylinder_10mm.gecm", gripper, primitive, 0.01f))
 *   std::cerr << map.getLastError () << "\n"; // missing, corrupted, or built for another setup
 * \endcode
 */
class CollisionMap
{
public:
  using Ptr = std::shared_ptr<CollisionMap>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const CollisionMap>; ///< shared pointer to const

  /** \brief Consecutive steps [s_end − length + 1, s_end] of one posture in one key. */
  struct PalmRun
  {
    std::uint16_t posture; ///< slice posture i·n2 + k
    std::uint16_t s_end;   ///< last angular step of the run
    std::uint16_t length;  ///< number of steps (≥ 1)
  };

  /** \brief A palm run plus the finger's opening interval per step, stored at
   * getOpeningLo/Hi()[data + i] for the sample j = t − s_end + i (ascending j). */
  struct FingerRun
  {
    std::uint16_t posture;  ///< slice posture i·n2 + k
    std::uint16_t s_end;    ///< last angular step of the run
    std::uint16_t length;   ///< number of steps (≥ 1)
    std::uint16_t reserved; ///< 0 (padding, written to files)
    std::uint32_t data;     ///< index of the run's first step in getOpeningLo() / getOpeningHi()
  };

  /** \brief Quantization levels of openings: level 255 is q_open. */
  static constexpr int kOpeningLevels = 255;

  /** \brief An empty map: build it with CollisionMapPrecompute or load() it. */
  CollisionMap () = default;

  /** \brief False once built by CollisionMapPrecompute or loaded. */
  bool empty () const { return key_count_ == 0; }

  /** \brief Cell size R of the polar grid and of the scene cells it expects, metres. */
  float getResolution () const { return resolution_; }

  /** \brief The gripper the map was built for. */
  const GripperModel& getGripper () const { return gripper_; }

  /** \brief The primitive grid the map was built for (pose: identity). */
  const GraspEnvelopePrimitive& getPrimitive () const { return primitive_; }

  /** \brief Distance within which a solid is listed for a bin centre, metres (√3·R). */
  float getMargin () const { return margin_; }

  /** \brief Radius of the reach cylinder about the primitive's z axis, metres. */
  float getReachRadius () const { return ring_count_ * resolution_; }

  /** \brief Height range [z0, z1] of the reach cylinder (primitive frame), metres. */
  Eigen::Vector2f getReachHeights () const { return {z0_, z0_ + height_count_ * resolution_}; }

  /** \brief True when the map was built for this gripper geometry (GripperModel::parameterHash(),
   * the name does not count), primitive grid (GraspEnvelopePrimitive::sameGrid(), the pose does
   * not count) and resolution (equal within 10⁻⁶ relative). A check: nothing is logged.
   * \param[in] gripper the gripper the caller will use
   * \param[in] primitive the primitive grid the caller will use
   * \param[in] resolution the cell size the caller expects, metres
   * \param[out] error receives the mismatch when not null (it names "gripper", "primitive" or
   * "resolution" and both values) */
  bool isCompatible (const GripperModel& gripper, const GraspEnvelopePrimitive& primitive, float resolution,
                     std::string* error = nullptr) const;

  /** \brief Polar bin of a point, for the collision pass.
   * \param[in] p the point, primitive frame, metres
   * \param[out] key the bin's key (ring, height, residue), < getKeyCount()
   * \param[out] t the angular step of the bin
   * \return false when \a p lies outside the reach cylinder */
  bool lookup (const Eigen::Vector3f& p, std::uint32_t& key, int& t) const
  {
    const float rho = std::sqrt (p.x () * p.x () + p.y () * p.y ());
    const float rf = rho * inv_resolution_;
    const float zf = (p.z () - z0_) * inv_resolution_;
    // Compared as floats before the conversion: a far point must not wrap to a negative index.
    if (!(zf >= 0.f) || !(rf >= 0.f) || !(rf < static_cast<float> (ring_count_))
        || !(zf < static_cast<float> (height_count_)))
      return false;
    const int ring = static_cast<int> (rf);
    const int zb = static_cast<int> (zf);
    if (zb >= height_count_)
      return false;
    float a = std::atan2 (p.y (), p.x ()) - angle0_;
    a -= two_pi_ * std::floor (a * inv_two_pi_);
    const int k = ring_bins_per_step_[ring];
    int bin = static_cast<int> (a * inv_step_ * k);
    const int bins = k * steps_;
    if (bin >= bins)
      bin -= bins;
    if (bin < 0)
      bin = 0;
    t = bin / k;
    key = ring_key_base_[ring] + static_cast<std::uint32_t> (zb * k + (bin - t * k));
    return true;
  }

  /** \brief Palm runs of \a key: [first, last). */
  std::pair<const PalmRun*, const PalmRun*> palmRuns (std::uint32_t key) const
  {
    return {palm_runs_.data () + palm_offsets_[key], palm_runs_.data () + palm_offsets_[key + 1]};
  }

  /** \brief Finger runs of \a key: [first, last). */
  std::pair<const FingerRun*, const FingerRun*> fingerRuns (std::uint32_t key) const
  {
    return {finger_runs_.data () + finger_offsets_[key], finger_runs_.data () + finger_offsets_[key + 1]};
  }

  // ------------------------------------------------------- approach footprints (optional)
  /** \brief True when the map holds approach footprints (built with
   * CollisionMapPrecompute::setApproachStandoff() > 0): for every slice posture, the palm and the
   * fingers swept back along the gripper's −z from the posture to the pre-grasp pose
   * getApproachStandoff() behind it (docs/collision_map_format.md, version 2). */
  bool hasApproach () const { return approach_standoff_ > 0.f; }

  /** \brief Stand-off of the approach footprints, metres (0: none). */
  float getApproachStandoff () const { return approach_standoff_; }

  /** \brief Approach palm runs of \a key: [first, last) (empty without approach footprints).
   * Same layout as palmRuns(): the palm box at some point of the approach comes within
   * getMargin() of the bin centre. */
  std::pair<const PalmRun*, const PalmRun*> approachPalmRuns (std::uint32_t key) const
  {
    if (!hasApproach ())
      return {nullptr, nullptr};
    return {approach_palm_runs_.data () + approach_palm_offsets_[key],
            approach_palm_runs_.data () + approach_palm_offsets_[key + 1]};
  }

  /** \brief Approach finger runs of \a key: [first, last); their opening intervals (at
   * getApproachOpeningLo/Hi()[data + i]) bound the openings at which a finger, at some point of
   * the approach, comes within getMargin() of the bin centre. */
  std::pair<const FingerRun*, const FingerRun*> approachFingerRuns (std::uint32_t key) const
  {
    if (!hasApproach ())
      return {nullptr, nullptr};
    return {approach_finger_runs_.data () + approach_finger_offsets_[key],
            approach_finger_runs_.data () + approach_finger_offsets_[key + 1]};
  }

  /** \brief Quantized lower opening bounds of the approach finger runs' steps. */
  const std::uint8_t* getApproachOpeningLo () const { return approach_opening_lo_.data (); }

  /** \brief Quantized upper opening bounds of the approach finger runs' steps. */
  const std::uint8_t* getApproachOpeningHi () const { return approach_opening_hi_.data (); }

  /** \brief Quantized lower opening bounds a of the finger runs' steps. */
  const std::uint8_t* getOpeningLo () const { return opening_lo_.data (); }

  /** \brief Quantized upper opening bounds b of the finger runs' steps. */
  const std::uint8_t* getOpeningHi () const { return opening_hi_.data (); }

  /** \brief Opening (radians) of quantization level \a level. */
  float openingOfLevel (int level) const { return gripper_.getOpeningMax () * level / kOpeningLevels; }

  /** \brief Number of slice postures n0 · n2. */
  int getPostureCount () const { return posture_count_; }

  /** \brief Number of angular steps n1. */
  int getStepCount () const { return steps_; }

  /** \brief Number of keys (ring, height, residue). */
  std::uint32_t getKeyCount () const { return key_count_; }

  /** \brief Total (posture, step) entries listed (palm + finger; approach footprints not
   * counted). */
  std::size_t getEntryCount () const;

  /** \brief Bytes held in memory by the tables. */
  std::size_t getMemoryBytes () const;

  /** \brief Writes the binary file of docs/collision_map_format.md (magic, version, JSON
   * header, tables, CRC-32), through a temporary file beside it (writeFileAtomically()): a
   * failed write leaves an existing file untouched.
   * \param[in] path the file to write
   * \param[out] error receives the reason when not null (a const operation keeps no last
   * error, so that a shared map stays safe to use concurrently)
   * \return false, logged, when the map is empty or the file cannot be written */
  bool save (const std::string& path, std::string* error = nullptr) const;

  /** \brief Replaces this map by the file \a path written by save(). False, logged and in
   * getLastError(), for a file that is missing, not a collision map (magic), of another
   * format version, truncated (shorter than its header declares) or corrupted (CRC mismatch,
   * bytes beyond the declared end or inconsistent tables); the map is unchanged then. */
  bool load (const std::string& path);

  /** \brief load() that also requires the file to be compatible (isCompatible()) with the
   * caller's setup; on a mismatch it fails like a bad file, naming the mismatch, and the map
   * is unchanged.
   * \param[in] path the file to read
   * \param[in] gripper the gripper the map must have been built for
   * \param[in] primitive the primitive grid the map must have been built for
   * \param[in] resolution the cell size the map must have, metres */
  bool load (const std::string& path, const GripperModel& gripper, const GraspEnvelopePrimitive& primitive,
             float resolution);

  /** \brief Why the last load() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  friend class CollisionMapPrecompute;

  void finalizeLookup ();

  // Reads and validates the file into the fresh map m without logging; false with the reason.
  static bool readMap (const std::string& path, CollisionMap& m, std::string& message);

  GripperModel gripper_;
  GraspEnvelopePrimitive primitive_;
  float resolution_ = 0.f;
  float margin_ = 0.f;
  float z0_ = 0.f;
  float angle0_ = 0.f;
  int ring_count_ = 0;
  int height_count_ = 0;
  int steps_ = 0;
  int posture_count_ = 0;
  std::uint32_t key_count_ = 0;
  std::vector<std::uint16_t> ring_bins_per_step_;
  std::vector<std::uint32_t> ring_key_base_;
  std::vector<std::uint32_t> palm_offsets_;
  std::vector<std::uint32_t> finger_offsets_;
  std::vector<PalmRun> palm_runs_;
  std::vector<FingerRun> finger_runs_;
  std::vector<std::uint8_t> opening_lo_;
  std::vector<std::uint8_t> opening_hi_;
  float approach_standoff_ = 0.f;
  std::vector<std::uint32_t> approach_palm_offsets_;
  std::vector<std::uint32_t> approach_finger_offsets_;
  std::vector<PalmRun> approach_palm_runs_;
  std::vector<FingerRun> approach_finger_runs_;
  std::vector<std::uint8_t> approach_opening_lo_;
  std::vector<std::uint8_t> approach_opening_hi_;
  // derived, for lookup()
  float inv_resolution_ = 0.f;
  float inv_step_ = 0.f;
  float two_pi_ = 6.28318530717958647692f;
  float inv_two_pi_ = 1.f / 6.28318530717958647692f;
  std::string last_error_;
};

/** \brief Builds a CollisionMap (paper Sec. III-B): rasterizes the palm and finger footprints
 * of one angular slice of the primitive's samples into the polar grid, conservatively.
 *
 * \code
 * pcl::CollisionMapPrecompute pre;
 * pre.setGripper (pcl::GripperModel::velvetFingers ());
 * pre.setPrimitive (pcl::GraspEnvelopePrimitive::cylinder ());
 * pre.setResolution (0.01f);
 * pcl::CollisionMap map;
 * if (pre.compute (map)) map.save ("cylinder_10mm.gecm");
 * else std::cerr << pre.getLastError () << "\n";
 * \endcode
 *
 * The slice postures are rasterized in parallel (setNumberOfThreads(); the map does not depend
 * on the thread count). Slow enough for the default grids (a fraction of a second to seconds,
 * against milliseconds for a collision pass) that programs build a map once and keep it in a
 * file (pcl_ge_precompute, the pipeline's cache).
 */
class CollisionMapPrecompute
{
public:
  /** \brief Progress report: \a done of \a total slice postures rasterized. */
  using ProgressCallback = std::function<void (int done, int total)>;

  /** \brief The gripper (default velvet_fingers). */
  void setGripper (const GripperModel& gripper) { gripper_ = gripper; }
  /** \brief The primitive grid (default: the cylinder of GraspEnvelopePrimitive()); its pose
   * is ignored, the map lives in the primitive frame. */
  void setPrimitive (const GraspEnvelopePrimitive& primitive) { primitive_ = primitive; }
  /** \brief Cell size R, metres (> 0; default 0.01). */
  void setResolution (float resolution) { resolution_ = resolution; }
  /** \brief Called after each slice posture with (done, total); with several threads, from
   * the worker that finished it (calls are serialized, done counts up). */
  void setProgressCallback (const ProgressCallback& cb) { progress_ = cb; }
  /** \brief Worker threads for compute() (0, the default: std::thread::hardware_concurrency()). */
  void setNumberOfThreads (int threads) { num_threads_ = std::max (0, threads); }
  /** \brief The thread count set by setNumberOfThreads() (0: all hardware threads). */
  int getNumberOfThreads () const { return num_threads_; }

  /** \brief Asked after every slice posture; when it returns true, compute() stops and
   * returns false with the error "cancelled" (grasp_envelope::kCancelledMessage), leaving the
   * map as it was. */
  void setCancelCallback (const grasp_envelope::CancelCallback& cb) { cancel_ = cb; }
  /** \brief Also rasterize the approach footprints: the palm and the fingers (at every opening)
   * swept back along the gripper's −z by \a standoff metres (≥ 0, finite; default 0: none), for
   * GraspEnvelopeEstimation::setCheckApproach(). The sweep is sampled at steps of at most R
   * and every sample grown by half a step, so the footprints stay conservative; building
   * takes about (1 + standoff / R) times longer for the fingers. */
  void setApproachStandoff (float standoff) { approach_standoff_ = standoff; }
  /** \brief Memory the precomputation may use, bytes (0, the default:
   * grasp_envelope::defaultMemoryBudgetBytes()). compute() estimates its working memory from the
   * solids' bounds before allocating and refuses a larger one (a huge gripper, a tiny
   * resolution). */
  void setMemoryBudget (std::size_t bytes) { memory_budget_ = bytes; }

  /** \brief Builds the map into \a map; false, logged and in getLastError(), naming the
   * problem (invalid gripper, resolution ≤ 0 or not finite, a primitive whose angular axis
   * does not wrap the full circle, a grid too large for the 16-bit tables, a map that
   * would exceed 2³² entries, or an estimate beyond the memory budget); \a map is unchanged then. */
  bool compute (CollisionMap& map);

  /** \brief Why the last compute() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  GripperModel gripper_;
  GraspEnvelopePrimitive primitive_;
  float resolution_ = 0.01f;
  float approach_standoff_ = 0.f;
  std::size_t memory_budget_ = 0;
  int num_threads_ = 0;
  ProgressCallback progress_;
  grasp_envelope::CancelCallback cancel_;
  std::string last_error_;
};

} // namespace pcl
