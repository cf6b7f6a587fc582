#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/impl/multi_tsdf_map.hpp>
#include <pcl_grasp_envelope/tsdf/instance_label_renderer.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map_io.h>
#include <pcl_grasp_envelope/tsdf/segment_association.h>

#include <pcl/console/print.h>
#include <pcl/exceptions.h>

#include <tsl/robin_map.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <omp.h>

namespace
{

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN ();

// Structure versions are unique over all maps, so that a cache keyed on one never mistakes
// another map (or a map after swap()) for the one it was built from.
std::uint64_t
newStructureVersion ()
{
  static std::atomic<std::uint64_t> counter{0};
  return ++counter;
}

// The map-frame points of the frame's \a pixels whose depth lies in [lo, hi].
std::vector<Eigen::Vector3f>
measuredPoints (const pcl::ProjectiveFrame& frame, const std::vector<int>& pixels, float lo, float hi)
{
  const Eigen::Matrix3f r = frame.camera_to_map.linear ();
  const Eigen::Vector3f t = frame.camera_to_map.translation ();
  std::vector<Eigen::Vector3f> points;
  points.reserve (pixels.size ());
  for (const int i : pixels)
  {
    const float d = frame.depth[i];
    if (d >= lo && d <= hi)
      points.push_back (r
                          * frame.intrinsics.backProject (static_cast<float> (i % frame.width),
                                                          static_cast<float> (i / frame.width), d)
                        + t);
  }
  return points;
}

} // namespace

// ------------------------------------------------------------------------ ObjectInstance
std::string
pcl::ObjectInstance::classLabel () const
{
  std::string best;
  std::size_t votes = 0;
  for (const auto& [name, n] : class_votes) // std::map: alphabetical, so ties keep the first
    if (n > votes)
      best = name, votes = n;
  return best;
}

// ------------------------------------------------------------------------- construction
pcl::MultiTSDFMap::MultiTSDFMap (const Parameters& parameters) :
  parameters_ (parameters), structure_version_ (newStructureVersion ())
{
  auto bad = [] (const std::string& what)
  { throw pcl::BadArgumentException ("MultiTSDFMap: " + what, __FILE__, "MultiTSDFMap", __LINE__); };
  if (!(parameters.min_association_iou > 0.f && parameters.min_association_iou <= 1.f))
    bad ("min_association_iou must be in (0, 1]");
  if (!(parameters.association_depth_tolerance > 0.f))
    bad ("association_depth_tolerance must be positive");
  background_ = std::make_shared<SparseTSDFVolume> (parameters.background); // throws on bad settings
  SparseTSDFVolume probe (parameters.instance);                             // validates them now
}

pcl::MultiTSDFMap::~MultiTSDFMap () = default;

bool
pcl::MultiTSDFMap::fail (const char* where, const std::string& message) const
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

void
pcl::MultiTSDFMap::mapsChanged ()
{
  structure_version_ = newStructureVersion ();
}

// ---------------------------------------------------------------------------- instances
std::vector<std::uint32_t>
pcl::MultiTSDFMap::getInstanceIds () const
{
  std::vector<std::uint32_t> ids;
  for (const auto& entry : instances_)
    ids.push_back (entry.first);
  return ids;
}

pcl::ObjectInstance::ConstPtr
pcl::MultiTSDFMap::getInstance (std::uint32_t id) const
{
  const auto it = instances_.find (id);
  return it == instances_.end () ? nullptr : it->second;
}

bool
pcl::MultiTSDFMap::removeInstance (std::uint32_t id)
{
  if (target_id_ == id)
    target_id_ = 0;
  if (instances_.erase (id) == 0)
    return false;
  {
    std::lock_guard<std::mutex> lock (bounds_mutex_);
    bounds_cache_.erase (id);
  }
  mapsChanged ();
  return true;
}

pcl::ObjectInstance::Ptr
pcl::MultiTSDFMap::createInstance (std::uint32_t id)
{
  auto instance = std::make_shared<ObjectInstance> ();
  instance->id = id;
  // Instance maps run one thread each, in parallel over instances (integrate()), unless
  // the parameters ask for a thread count.
  SparseTSDFVolumeParameters p = parameters_.instance;
  if (p.num_threads <= 0)
    p.num_threads = 1;
  instance->volume = std::make_shared<SparseTSDFVolume> (p);
  instance->measured_points = MeasuredPointSet (measuredPointSpacing ());
  instances_[id] = instance;
  next_id_ = std::max (next_id_, id + 1);
  mapsChanged ();
  return instance;
}

bool
pcl::MultiTSDFMap::addInstance (const ObjectInstance::Ptr& instance)
{
  constexpr const char* kWhere = "pcl::MultiTSDFMap::addInstance";
  if (!instance || !instance->volume)
    return fail (kWhere, "the instance has no volume");
  if (instance->id == 0 || instances_.count (instance->id))
    return fail (kWhere, "instance id " + std::to_string (instance->id) + " is zero or taken");
  if (std::abs (instance->volume->getVoxelSize () - parameters_.instance.voxel_size) > 1e-7f)
    return fail (kWhere, "instance " + std::to_string (instance->id) + " has voxel size "
                           + std::to_string (instance->volume->getVoxelSize ())
                           + " m but the map's instances have "
                           + std::to_string (parameters_.instance.voxel_size) + " m");
  instances_[instance->id] = instance;
  next_id_ = std::max (next_id_, instance->id + 1);
  mapsChanged ();
  last_error_.clear ();
  return true;
}

bool
pcl::MultiTSDFMap::setBackground (const SparseTSDFVolume::Ptr& background)
{
  constexpr const char* kWhere = "pcl::MultiTSDFMap::setBackground";
  if (!background)
    return fail (kWhere, "the background volume is null");
  if (std::abs (background->getVoxelSize () - parameters_.background.voxel_size) > 1e-7f)
    return fail (kWhere, "the background volume has voxel size "
                           + std::to_string (background->getVoxelSize ()) + " m but the map's background has "
                           + std::to_string (parameters_.background.voxel_size) + " m");
  background_ = background;
  mapsChanged ();
  last_error_.clear ();
  return true;
}

void
pcl::MultiTSDFMap::setNextInstanceId (std::uint32_t id)
{
  next_id_ = std::max (id, instances_.empty () ? 1u : instances_.rbegin ()->first + 1);
}

void
pcl::MultiTSDFMap::swap (MultiTSDFMap& other)
{
  if (&other == this)
    return;
  std::swap (parameters_, other.parameters_);
  std::swap (background_, other.background_);
  std::swap (instances_, other.instances_);
  std::swap (next_id_, other.next_id_);
  std::swap (target_id_, other.target_id_);
  std::swap (association_, other.association_);
  mapsChanged ();
  other.mapsChanged ();
  {
    std::lock_guard<std::mutex> lock (bounds_mutex_);
    bounds_cache_.clear ();
  }
  std::lock_guard<std::mutex> lock (other.bounds_mutex_);
  other.bounds_cache_.clear ();
}

std::size_t
pcl::MultiTSDFMap::memoryUsage () const
{
  std::size_t bytes = background_->memoryUsage ();
  for (const auto& entry : instances_)
    bytes += entry.second->volume->memoryUsage ();
  return bytes;
}

// ---------------------------------------------------------------------------- integration
void
pcl::MultiTSDFMap::setInputLabels (const std::vector<std::uint32_t>& labels, int width, int height)
{
  input_.labels = labels;
  labels_width_ = width;
  labels_height_ = height;
  has_labels_ = true;
}

bool
pcl::MultiTSDFMap::integrate ()
{
  constexpr const char* kWhere = "pcl::MultiTSDFMap::integrate";
  if (!has_input_)
    return fail (kWhere, "no input: call setInputCloud() first");
  if (!input_error_.empty ())
    return fail (kWhere, input_error_);
  if (!has_labels_)
    return fail (kWhere,
                 std::string ("labels absent: the cloud type has no label field and no setInputLabels() was "
                              "given (mode ")
                   + (parameters_.label_mode == InstanceLabelMode::CONSISTENT_IDS ? "consistent ids"
                                                                                  : "per-frame segments")
                   + " needs labels)");
  if (labels_width_ != input_.width || labels_height_ != input_.height
      || input_.labels.size () != input_.numPixels ())
    return fail (kWhere, "label image is " + std::to_string (labels_width_) + " × "
                           + std::to_string (labels_height_) + " (" + std::to_string (input_.labels.size ())
                           + " labels) but the cloud is " + std::to_string (input_.width) + " × "
                           + std::to_string (input_.height));
  if (has_intrinsics_)
    input_.intrinsics = intrinsics_;
  else if (has_estimated_intrinsics_)
    input_.intrinsics = estimated_intrinsics_;
  else
    return fail (kWhere, "no intrinsics given and they could not be estimated from the cloud");
  input_.camera_to_map = pose_;
  return integrate (input_);
}

bool
pcl::MultiTSDFMap::integrate (const ProjectiveFrame& frame)
{
  constexpr const char* kWhere = "pcl::MultiTSDFMap::integrate";
  std::string error;
  if (!frame.isValid (&error))
    return fail (kWhere, error);
  if (frame.labels.empty ())
    return fail (kWhere, "the frame has no labels (ProjectiveFrame::labels): a MultiTSDFMap needs them");
  FrameSegments segments;
  if (collectFrameSegments (frame, parameters_.background_label, segments) == 0)
    return fail (kWhere, "the frame has no valid depth (empty or all-NaN)");
  if (!label_renderer_)
    label_renderer_ = std::make_unique<InstanceLabelRenderer> ();
  FrameAssociation a = associateSegments (*this, frame, segments, *label_renderer_);
  // Ids of new instances are taken now, even if their first integration fails below.
  for (const std::uint32_t id : a.new_instances)
    next_id_ = std::max (next_id_, id + 1);

  // Background: every pixel; object pixels (matched, new or ignored) only carve free space.
  const std::size_t n = frame.numPixels ();
  ProjectiveFrame background;
  background.width = frame.width;
  background.height = frame.height;
  background.depth = frame.depth;
  if (parameters_.background.use_color)
    background.rgb = frame.rgb;
  if (frame.carve_only.empty ())
    background.carve_only.assign (n, 0);
  else
    background.carve_only = frame.carve_only;
  for (const auto& entry : segments)
    for (const int i : entry.second)
      background.carve_only[i] = 1;
  background.intrinsics = frame.intrinsics;
  background.camera_to_map = frame.camera_to_map;
  if (!background_->integrate (background))
    return fail (kWhere, "the background map rejected the frame: " + background_->getLastError ());

  // Instances: each through a crop of the image around its pixels (exact: pixels outside
  // the crop have no depth for this instance anyway), so small objects cost little. The
  // instance maps are integrated in parallel, one thread each (see createInstance).
  const Eigen::Matrix3f r = frame.camera_to_map.linear ();
  const Eigen::Vector3f t = frame.camera_to_map.translation ();
  const bool instance_color = parameters_.instance.use_color && !frame.rgb.empty ();
  struct Job
  {
    std::uint32_t label = 0, id = 0;
    ProjectiveFrame crop;
    Eigen::AlignedBox3f box;
    std::vector<Eigen::Vector3f> points; // measured points within the instance depth range
    ObjectInstance::Ptr instance;
    bool is_new = false, ok = false;
  };
  std::vector<Job> jobs;
  jobs.reserve (a.segment_to_instance.size ());
  for (const auto& [label, id] : a.segment_to_instance)
  {
    const std::vector<int>& pixels = segments.at (label);
    int u0 = frame.width, v0 = frame.height, u1 = -1, v1 = -1;
    for (const int i : pixels)
    {
      const int u = i % frame.width, v = i / frame.width;
      u0 = std::min (u0, u);
      u1 = std::max (u1, u);
      v0 = std::min (v0, v);
      v1 = std::max (v1, v);
    }
    Job job;
    job.label = label;
    job.id = id;
    ProjectiveFrame& crop = job.crop;
    crop.width = u1 - u0 + 1;
    crop.height = v1 - v0 + 1;
    crop.depth.assign (crop.numPixels (), kNaN);
    if (instance_color)
      crop.rgb.assign (3 * crop.numPixels (), 0);
    for (const int i : pixels)
    {
      const int u = i % frame.width, v = i / frame.width;
      const std::size_t c = static_cast<std::size_t> (v - v0) * crop.width + (u - u0);
      crop.depth[c] = frame.depth[i];
      if (instance_color)
        std::copy_n (&frame.rgb[3 * static_cast<std::size_t> (i)], 3, &crop.rgb[3 * c]);
      const float d = frame.depth[i];
      const Eigen::Vector3f p
        = r * frame.intrinsics.backProject (static_cast<float> (u), static_cast<float> (v), d) + t;
      job.box.extend (p);
      if (d >= parameters_.instance.min_depth && d <= parameters_.instance.max_depth)
        job.points.push_back (p);
    }
    crop.intrinsics = frame.intrinsics;
    crop.intrinsics.cx -= static_cast<float> (u0);
    crop.intrinsics.cy -= static_cast<float> (v0);
    crop.intrinsics.width = crop.width;
    crop.intrinsics.height = crop.height;
    crop.camera_to_map = frame.camera_to_map;
    job.is_new = !instances_.count (id);
    job.instance = job.is_new ? createInstance (id) : instances_.at (id);
    jobs.push_back (std::move (job));
  }
  const int num_jobs = static_cast<int> (jobs.size ());
  const int threads
    = parameters_.instance.num_threads > 0 ? 1 : std::max (1, std::min (omp_get_max_threads (), num_jobs));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int j = 0; j < num_jobs; ++j)
    jobs[j].ok = jobs[j].instance->volume->integrate (jobs[j].crop);
  for (const Job& job : jobs)
  {
    if (!job.ok)
    {
      PCL_WARN ("[pcl::MultiTSDFMap::integrate] instance %u rejected segment %u (%s); skipped\n", job.id,
                job.label, job.instance->volume->getLastError ().c_str ());
      if (job.is_new)
      {
        instances_.erase (job.id);
        mapsChanged ();
        a.new_instances.erase (std::remove (a.new_instances.begin (), a.new_instances.end (), job.id),
                               a.new_instances.end ());
      }
      continue;
    }
    ObjectInstance& instance = *job.instance;
    ++instance.observations;
    instance.observed_pixels += segments.at (job.label).size ();
    // The measurements themselves (within the instance map's depth range), for contact.
    instance.measured_points.add (job.points);
    instance.point_bounds.extend (job.box);
    const auto cls = segment_classes_.find (job.label);
    if (cls != segment_classes_.end () && !cls->second.empty ())
      ++instance.class_votes[cls->second];
  }
  // Measured points that joined no instance (segments too small for one, segments an
  // instance rejected) only carved the background: keep them as background evidence, so that
  // no measured point is forgotten.
  {
    std::vector<int> orphans;
    for (const std::uint32_t label : a.ignored_segments)
    {
      const auto seg = segments.find (label);
      if (seg != segments.end ())
        orphans.insert (orphans.end (), seg->second.begin (), seg->second.end ());
    }
    for (const Job& job : jobs)
      if (!job.ok)
        orphans.insert (orphans.end (), segments.at (job.label).begin (), segments.at (job.label).end ());
    const std::vector<Eigen::Vector3f> points
      = measuredPoints (frame, orphans, parameters_.background.min_depth, parameters_.background.max_depth);
    if (!background_->addEvidencePoints (points))
      PCL_WARN (
        "[pcl::MultiTSDFMap::integrate] %zu points of segments without an instance are not kept (%s)\n",
        points.size (), background_->getLastError ().c_str ());
  }
  for (auto it = a.segment_to_instance.begin (); it != a.segment_to_instance.end ();)
    it = instances_.count (it->second) ? std::next (it) : a.segment_to_instance.erase (it);
  segment_classes_.clear ();
  association_ = std::move (a);
  last_error_.clear ();
  return true;
}

// ------------------------------------------------------------------------------- surfaces
void
pcl::grasp_envelope::detail::extractSurfacePoints (const SparseTSDFVolume& volume,
                                                   pcl::PointCloud<pcl::PointXYZ>& points)
{
  points.clear ();
  const float vs = volume.getVoxelSize ();
  constexpr int side = TSDFBlock::kSide;
  for (const Eigen::Vector3i& b : volume.getBlockIndices ())
  {
    const TSDFBlock* block = volume.findBlock (b);
    if (!block)
      continue;
    const TSDFBlock* next[3]
      = {volume.findBlock (b + Eigen::Vector3i::UnitX ()), volume.findBlock (b + Eigen::Vector3i::UnitY ()),
         volume.findBlock (b + Eigen::Vector3i::UnitZ ())};
    for (int k = 0; k < side; ++k)
      for (int j = 0; j < side; ++j)
        for (int i = 0; i < side; ++i)
        {
          const TSDFVoxel v = block->voxel (TSDFBlock::linear (i, j, k));
          if (!(v.weight > 0.f))
            continue;
          const Eigen::Vector3i local (i, j, k);
          for (int axis = 0; axis < 3; ++axis)
          {
            Eigen::Vector3i nl = local;
            ++nl[axis];
            const TSDFBlock* nb = block;
            if (nl[axis] == side)
            {
              nb = next[axis];
              nl[axis] = 0;
            }
            if (!nb)
              continue;
            const TSDFVoxel w = nb->voxel (TSDFBlock::linear (nl.x (), nl.y (), nl.z ()));
            if (!(w.weight > 0.f) || ((v.sdf > 0.f) == (w.sdf > 0.f)))
              continue;
            const float s = v.sdf / (v.sdf - w.sdf);
            Eigen::Vector3f p = ((b * side + local).cast<float> () + Eigen::Vector3f::Constant (0.5f)) * vs;
            p[axis] += s * vs;
            points.push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
          }
        }
  }
  points.width = static_cast<std::uint32_t> (points.size ());
  points.height = 1;
}

bool
pcl::MultiTSDFMap::getInstanceSurface (std::uint32_t id, pcl::PointCloud<pcl::PointXYZ>& surface) const
{
  const auto it = instances_.find (id);
  if (it == instances_.end ())
  {
    surface.clear ();
    return grasp_envelope::reportError ("pcl::MultiTSDFMap::getInstanceSurface",
                                        "no instance with id " + std::to_string (id) + " (the map has "
                                          + std::to_string (instances_.size ()) + ")");
  }
  grasp_envelope::detail::extractSurfacePoints (*it->second->volume, surface);
  return true;
}

void
pcl::MultiTSDFMap::getSurfaceCloud (pcl::PointCloud<pcl::PointXYZL>& surface) const
{
  surface.clear ();
  pcl::PointCloud<pcl::PointXYZ> points;
  auto append = [&] (std::uint32_t label)
  {
    for (const auto& p : points)
    {
      pcl::PointXYZL q;
      q.x = p.x;
      q.y = p.y;
      q.z = p.z;
      q.label = label;
      surface.push_back (q);
    }
  };
  grasp_envelope::detail::extractSurfacePoints (*background_, points);
  append (parameters_.background_label);
  for (const auto& [id, instance] : instances_)
  {
    grasp_envelope::detail::extractSurfacePoints (*instance->volume, points);
    append (id);
  }
  surface.width = static_cast<std::uint32_t> (surface.size ());
  surface.height = 1;
}

std::uint32_t
pcl::MultiTSDFMap::instanceAt (const Eigen::Vector3f& p) const
{
  std::uint32_t best = 0;
  float best_sdf = std::numeric_limits<float>::infinity ();
  for (const auto& [id, instance] : instances_)
  {
    TSDFVoxel v;
    const float occupied = 0.5f * std::sqrt (3.f) * instance->volume->getVoxelSize ();
    if (instance->volume->getVoxel (instance->volume->voxelIndexOf (p), v) && v.weight > 0.f
        && v.sdf <= occupied && std::abs (v.sdf) < best_sdf)
    {
      best = id;
      best_sdf = std::abs (v.sdf);
    }
  }
  return best;
}

// ------------------------------------------------------------------------- occupancy
bool
pcl::MultiTSDFMap::setTargetInstance (std::uint32_t id)
{
  if (!instances_.count (id))
    return fail ("pcl::MultiTSDFMap::setTargetInstance", "no instance with id " + std::to_string (id)
                                                           + " (the map has "
                                                           + std::to_string (instances_.size ()) + ")");
  target_id_ = id;
  last_error_.clear ();
  return true;
}

bool
pcl::MultiTSDFMap::getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                             std::vector<OccupancyCell>& cells) const
{
  if (!(resolution > 0.f) || !std::isfinite (resolution) || region.isEmpty () || !region.min ().allFinite ()
      || !region.max ().allFinite ())
    return grasp_envelope::reportError ("pcl::MultiTSDFMap::getCells",
                                        "resolution must be positive and the region finite and non-empty");
  tsl::robin_map<std::uint64_t, OccupancyCell, grasp_envelope::CellKeyHash> merged;
  std::vector<OccupancyCell> part;
  if (!background_->getCells (region, resolution, include_unknown, part))
    return false;
  for (const OccupancyCell& c : part)
    merged[grasp_envelope::packCellKey (c.index)] = c;
  // Instances override: CellLabel is ordered Unknown < Background < OtherObject < Target.
  for (const auto& [id, instance] : instances_)
  {
    const Eigen::AlignedBox3f& b = instanceBounds (id);
    if (b.isEmpty () || !b.intersects (region))
      continue;
    part.clear ();
    if (!instance->volume->getCells (region.intersection (b), resolution, false, part))
      return false;
    const CellLabel label = id == target_id_ ? CellLabel::TARGET : CellLabel::OTHER_OBJECT;
    for (OccupancyCell c : part)
    {
      c.label = label;
      auto it = merged.find (grasp_envelope::packCellKey (c.index));
      if (it == merged.end ())
        merged.emplace (grasp_envelope::packCellKey (c.index), c);
      else if (static_cast<int> (label) > static_cast<int> (it->second.label))
        it.value ().label = label;
    }
  }
  // Instances whose maps reach into the region, with their bounds (fetched once).
  std::vector<std::pair<Eigen::AlignedBox3f, const SparseTSDFVolume*>> near;
  for (const auto& [id, instance] : instances_)
  {
    const Eigen::AlignedBox3f& b = instanceBounds (id);
    if (!b.isEmpty () && b.intersects (region))
      near.emplace_back (b, instance->volume.get ());
  }
  cells.reserve (cells.size () + merged.size ());
  for (const auto& entry : merged)
  {
    const OccupancyCell& c = entry.second;
    if (c.label == CellLabel::UNKNOWN)
    {
      // Unknown to the background, but an instance map may have seen it free.
      const Eigen::Vector3f centre = (c.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * resolution;
      bool seen_free = false;
      for (const auto& [box, volume] : near)
        if (box.contains (centre) && volume->labelAt (centre, resolution) == CellLabel::FREE)
        {
          seen_free = true;
          break;
        }
      if (seen_free)
        continue;
    }
    cells.push_back (c);
  }
  return true;
}

pcl::CellLabel
pcl::MultiTSDFMap::labelAt (const Eigen::Vector3f& p, float resolution) const
{
  CellLabel best = CellLabel::FREE;
  bool instance_free = false;
  for (const auto& [id, instance] : instances_)
  {
    if (!instanceBounds (id).contains (p))
      continue;
    const CellLabel l = instance->volume->labelAt (p, resolution);
    if (l == CellLabel::BACKGROUND) // a SparseTSDFVolume reports occupied cells as Background
    {
      const CellLabel mine = id == target_id_ ? CellLabel::TARGET : CellLabel::OTHER_OBJECT;
      if (static_cast<int> (mine) > static_cast<int> (best))
        best = mine;
    }
    else if (l == CellLabel::FREE)
      instance_free = true;
  }
  if (best != CellLabel::FREE)
    return best;
  const CellLabel bg = background_->labelAt (p, resolution);
  if (bg == CellLabel::UNKNOWN && instance_free)
    return CellLabel::FREE;
  return bg;
}

void
pcl::MultiTSDFMap::getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                                           std::vector<Eigen::Vector3f>& points) const
{
  const auto it = instances_.find (target_id_);
  if (target_id_ == 0 || it == instances_.end () || region.isEmpty ())
    return;
  const SparseTSDFVolume& volume = *it->second->volume;
  pcl::PointCloud<pcl::PointXYZ> surface;
  grasp_envelope::detail::extractSurfacePoints (volume, surface);
  for (const auto& p : surface)
  {
    const Eigen::Vector3f q = p.getVector3fMap ();
    if (region.contains (q))
      points.push_back (q);
  }
  it->second->measured_points.getPointsInside (region, points);
}

float
pcl::MultiTSDFMap::measuredPointSpacing () const
{
  const float s = parameters_.measured_point_spacing;
  return std::isfinite (s) && s > 0.f ? s : 0.25f * parameters_.instance.voxel_size;
}

const Eigen::AlignedBox3f&
pcl::MultiTSDFMap::instanceBounds (std::uint32_t id) const
{
  // SparseTSDFVolume::bounds() visits every block: cache it per instance, keyed by the volume's
  // modification count (queries run concurrently, hence the lock).
  std::lock_guard<std::mutex> lock (bounds_mutex_);
  const ObjectInstance& instance = *instances_.at (id);
  auto& entry = bounds_cache_[id];
  if (entry.volume != instance.volume.get () || entry.modification != instance.volume->modificationCount ())
  {
    entry.volume = instance.volume.get ();
    entry.modification = instance.volume->modificationCount ();
    entry.box = instance.volume->bounds ();
  }
  return entry.box;
}

Eigen::AlignedBox3f
pcl::MultiTSDFMap::bounds () const
{
  Eigen::AlignedBox3f b = background_->bounds ();
  for (const auto& entry : instances_)
  {
    const Eigen::AlignedBox3f& ib = instanceBounds (entry.first);
    if (!ib.isEmpty ())
      b.extend (ib);
  }
  return b;
}

// ---------------------------------------------------------------------------- persistence
bool
pcl::MultiTSDFMap::save (const std::string& directory) const
{
  if (!saveMultiTSDFMap (*this, directory, &last_error_))
    return false;
  last_error_.clear ();
  return true;
}

bool
pcl::MultiTSDFMap::load (const std::string& directory)
{
  if (!loadMultiTSDFMap (directory, *this, &last_error_))
    return false;
  last_error_.clear ();
  return true;
}

#define PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT(T)                                                               \
  template void pcl::MultiTSDFMap::setInputCloud<T> (const std::shared_ptr<const pcl::PointCloud<T>>&);
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZ)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZL)
#undef PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT
