#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/tsdf/impl/multi_tsdf_map.hpp>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/exceptions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <nlohmann/json.hpp>
#include <tsl/robin_map.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <omp.h>
#include <sstream>
#include <tuple>

#include "sparse_tsdf_volume_impl.h" // grasp_envelope::detail::KeyHash

namespace
{

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN ();
constexpr const char* kFormat = "pcl_grasp_envelope/multi_tsdf_map/1";

std::uint64_t
packCell (const Eigen::Vector3i& c)
{
  constexpr std::int64_t off = 1 << 20;
  return (static_cast<std::uint64_t> (c.x () + off) & 0x1fffff)
         | ((static_cast<std::uint64_t> (c.y () + off) & 0x1fffff) << 21)
         | ((static_cast<std::uint64_t> (c.z () + off) & 0x1fffff) << 42);
}

nlohmann::json
volumeParametersToJson (const pcl::SparseTSDFVolumeParameters& p)
{
  return {{"voxel_size", p.voxel_size},
          {"truncation_distance", p.truncation_distance},
          {"max_weight", p.max_weight},
          {"use_color", p.use_color},
          {"depth_weighting", p.depth_weighting},
          {"min_depth", p.min_depth},
          {"max_depth", p.max_depth},
          {"track_free_space", p.track_free_space}};
}

pcl::SparseTSDFVolumeParameters
volumeParametersFromJson (const nlohmann::json& j)
{
  pcl::SparseTSDFVolumeParameters p;
  p.voxel_size = j.at ("voxel_size").get<float> ();
  p.truncation_distance = j.at ("truncation_distance").get<float> ();
  p.max_weight = j.at ("max_weight").get<float> ();
  p.use_color = j.at ("use_color").get<bool> ();
  p.depth_weighting = j.at ("depth_weighting").get<bool> ();
  p.min_depth = j.at ("min_depth").get<float> ();
  p.max_depth = j.at ("max_depth").get<float> ();
  p.track_free_space = j.at ("track_free_space").get<bool> ();
  return p;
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
struct pcl::MultiTSDFMap::PreparedFrame
{
  CameraIntrinsics k;
  Eigen::Isometry3f camera_to_map;
  int width = 0, height = 0;
  const float* depth = nullptr; // metres, NaN = none
  const std::uint32_t* labels = nullptr;
  std::map<std::uint32_t, std::vector<int>> segments; // label → pixels with depth
};

pcl::MultiTSDFMap::MultiTSDFMap (const Parameters& parameters) : parameters_ (parameters)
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

void
pcl::MultiTSDFMap::setInputLabels (const std::vector<std::uint32_t>& labels, int width, int height)
{
  input_labels_ = labels;
  labels_width_ = width;
  labels_height_ = height;
  has_labels_ = true;
}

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
  ++structure_version_;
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
  instances_[id] = instance;
  next_id_ = std::max (next_id_, id + 1);
  ++structure_version_;
  return instance;
}

// ---------------------------------------------------------------------------- integration
bool
pcl::MultiTSDFMap::prepareFrame (PreparedFrame& f, std::string& why) const
{
  if (!has_input_)
  {
    why = "no input: call setInputCloud() first";
    return false;
  }
  if (!input_organized_)
  {
    why = "the input cloud is not organized (" + std::to_string (input_width_) + " x "
          + std::to_string (input_height_) + "); projective integration needs an organized cloud";
    return false;
  }
  if (!has_labels_)
  {
    why = std::string (
            "labels absent: the cloud type has no label field and no setInputLabels() was given (mode ")
          + (parameters_.label_mode == InstanceLabelMode::CONSISTENT_IDS ? "consistent ids"
                                                                         : "per-frame segments")
          + " needs labels)";
    return false;
  }
  if (labels_width_ != input_width_ || labels_height_ != input_height_
      || input_labels_.size () != static_cast<std::size_t> (input_width_) * input_height_)
  {
    why = "label image is " + std::to_string (labels_width_) + " x " + std::to_string (labels_height_) + " ("
          + std::to_string (input_labels_.size ()) + " labels) but the cloud is "
          + std::to_string (input_width_) + " x " + std::to_string (input_height_);
    return false;
  }
  if (has_intrinsics_)
    f.k = intrinsics_;
  else if (has_estimated_intrinsics_)
    f.k = estimated_intrinsics_;
  else
  {
    why = "no intrinsics given and they could not be estimated from the cloud";
    return false;
  }
  if (!grasp_envelope::detail::checkProjection (f.k, input_width_, input_height_, pose_, why))
    return false;
  f.camera_to_map = pose_;
  f.width = input_width_;
  f.height = input_height_;
  f.depth = input_depth_.data ();
  f.labels = input_labels_.data ();
  const std::size_t n = input_depth_.size ();
  std::size_t valid = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    const float d = input_depth_[i];
    if (!(d > 0.f))
      continue;
    ++valid;
    if (input_labels_[i] != parameters_.background_label)
      f.segments[input_labels_[i]].push_back (static_cast<int> (i));
  }
  if (valid == 0)
  {
    why = "the frame has no valid depth (empty or all-NaN)";
    return false;
  }
  return true;
}

void
pcl::MultiTSDFMap::associateSegments (const PreparedFrame& f, FrameAssociation& a)
{
  const bool consistent = parameters_.label_mode == InstanceLabelMode::CONSISTENT_IDS;
  std::vector<std::uint32_t> unmatched;
  if (consistent)
  {
    for (const auto& [label, pixels] : f.segments)
    {
      if (label != 0 && instances_.count (label))
        a.segment_to_instance[label] = label;
      else
        unmatched.push_back (label);
    }
  }
  else
  {
    // Sec. "labels in": overlap with the label image the current maps raycast into the view.
    std::vector<std::uint32_t> rendered;
    std::vector<float> rendered_depth;
    if (!instances_.empty ())
      renderLabels (f.k, f.camera_to_map, rendered, &rendered_depth);
    std::map<std::uint32_t, std::size_t> rendered_area;
    for (const std::uint32_t r : rendered)
      if (r != 0)
        ++rendered_area[r];
    std::vector<std::tuple<float, std::uint32_t, std::uint32_t>> candidates; // IoU, segment, instance
    for (const auto& [label, pixels] : f.segments)
    {
      std::map<std::uint32_t, std::size_t> overlap;
      if (!rendered.empty ())
        for (const int i : pixels)
        {
          const std::uint32_t r = rendered[i];
          if (r != 0 && std::abs (rendered_depth[i] - f.depth[i]) <= parameters_.association_depth_tolerance)
            ++overlap[r];
        }
      for (const auto& [instance, common] : overlap)
      {
        const float iou = static_cast<float> (common)
                          / static_cast<float> (pixels.size () + rendered_area[instance] - common);
        if (iou >= parameters_.min_association_iou)
          candidates.emplace_back (iou, label, instance);
      }
    }
    // Greedy one-to-one matching, best overlaps first.
    std::sort (candidates.begin (), candidates.end (),
               [] (const auto& x, const auto& y) { return std::get<0> (x) > std::get<0> (y); });
    std::map<std::uint32_t, bool> instance_taken;
    for (const auto& [iou, label, instance] : candidates)
      if (!a.segment_to_instance.count (label) && !instance_taken[instance])
      {
        a.segment_to_instance[label] = instance;
        a.segment_iou[label] = iou;
        instance_taken[instance] = true;
      }
    for (const auto& entry : f.segments)
      if (!a.segment_to_instance.count (entry.first))
        unmatched.push_back (entry.first);
  }
  for (const std::uint32_t label : unmatched)
  {
    if (f.segments.at (label).size () < parameters_.min_segment_pixels || (consistent && label == 0))
    {
      a.ignored_segments.push_back (label);
      continue;
    }
    const std::uint32_t id = consistent ? label : next_id_;
    a.segment_to_instance[label] = id;
    a.new_instances.push_back (id);
    if (!consistent)
      ++next_id_; // reserved now; the instance is created when its first integration succeeds
  }
}

bool
pcl::MultiTSDFMap::integrate ()
{
  PreparedFrame f;
  std::string why;
  if (!prepareFrame (f, why))
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::integrate] %s\n", why.c_str ());
    return false;
  }
  FrameAssociation a;
  associateSegments (f, a);

  // Background: every pixel; object pixels (matched, new or ignored) only carve free space.
  const std::size_t n = static_cast<std::size_t> (f.width) * f.height;
  std::vector<std::uint8_t> carve_only (n, 0);
  for (const auto& entry : f.segments)
    for (const int i : entry.second)
      carve_only[i] = 1;
  background_->setInputDepthImage (f.depth, f.width, f.height);
  background_->setInputCarveOnlyMask (std::move (carve_only));
  background_->setIntrinsics (f.k);
  background_->setSensorPose (f.camera_to_map);
  if (!background_->integrate ())
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::integrate] the background map rejected the frame (see above)\n");
    background_->setInputCarveOnlyMask ({});
    return false;
  }
  background_->setInputCarveOnlyMask ({});

  // Instances: each through a crop of the image around its pixels (exact: pixels outside
  // the crop have no depth for this instance anyway), so small objects cost little. The
  // instance maps are integrated in parallel, one thread each (see createInstance).
  const Eigen::Matrix3f r = f.camera_to_map.linear ();
  const Eigen::Vector3f t = f.camera_to_map.translation ();
  struct Job
  {
    std::uint32_t label = 0, id = 0;
    std::vector<float> crop;
    CameraIntrinsics k;
    Eigen::AlignedBox3f box;
    ObjectInstance::Ptr instance;
    bool is_new = false, ok = false;
  };
  std::vector<Job> jobs;
  jobs.reserve (a.segment_to_instance.size ());
  for (const auto& [label, id] : a.segment_to_instance)
  {
    const std::vector<int>& pixels = f.segments.at (label);
    int u0 = f.width, v0 = f.height, u1 = -1, v1 = -1;
    for (const int i : pixels)
    {
      const int u = i % f.width, v = i / f.width;
      u0 = std::min (u0, u);
      u1 = std::max (u1, u);
      v0 = std::min (v0, v);
      v1 = std::max (v1, v);
    }
    Job job;
    job.label = label;
    job.id = id;
    const int cw = u1 - u0 + 1, ch = v1 - v0 + 1;
    job.crop.assign (static_cast<std::size_t> (cw) * ch, kNaN);
    for (const int i : pixels)
    {
      const int u = i % f.width, v = i / f.width;
      job.crop[static_cast<std::size_t> (v - v0) * cw + (u - u0)] = f.depth[i];
      job.box.extend (r * f.k.backProject (static_cast<float> (u), static_cast<float> (v), f.depth[i]) + t);
    }
    job.k = f.k;
    job.k.cx -= static_cast<float> (u0);
    job.k.cy -= static_cast<float> (v0);
    job.k.width = cw;
    job.k.height = ch;
    job.is_new = !instances_.count (id);
    job.instance = job.is_new ? createInstance (id) : instances_.at (id);
    jobs.push_back (std::move (job));
  }
  const int num_jobs = static_cast<int> (jobs.size ());
  const int threads
    = parameters_.instance.num_threads > 0 ? 1 : std::max (1, std::min (omp_get_max_threads (), num_jobs));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int j = 0; j < num_jobs; ++j)
  {
    Job& job = jobs[j];
    SparseTSDFVolume& volume = *job.instance->volume;
    volume.setInputDepthImage (job.crop.data (), job.k.width, job.k.height);
    volume.setIntrinsics (job.k);
    volume.setSensorPose (f.camera_to_map);
    job.ok = volume.integrate ();
  }
  for (const Job& job : jobs)
  {
    if (!job.ok)
    {
      PCL_WARN ("[pcl::MultiTSDFMap::integrate] instance %u rejected segment %u (see above); skipped\n",
                job.id, job.label);
      if (job.is_new)
      {
        instances_.erase (job.id);
        ++structure_version_;
        a.new_instances.erase (std::remove (a.new_instances.begin (), a.new_instances.end (), job.id),
                               a.new_instances.end ());
      }
      continue;
    }
    ObjectInstance& instance = *job.instance;
    ++instance.observations;
    instance.observed_pixels += f.segments.at (job.label).size ();
    instance.point_bounds.extend (job.box);
    const auto cls = segment_classes_.find (job.label);
    if (cls != segment_classes_.end () && !cls->second.empty ())
      ++instance.class_votes[cls->second];
  }
  for (auto it = a.segment_to_instance.begin (); it != a.segment_to_instance.end ();)
    it = instances_.count (it->second) ? std::next (it) : a.segment_to_instance.erase (it);
  segment_classes_.clear ();
  association_ = std::move (a);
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
          const TSDFVoxel& v = block->voxels[TSDFBlock::linear (i, j, k)];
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
            const TSDFVoxel& w = nb->voxels[TSDFBlock::linear (nl.x (), nl.y (), nl.z ())];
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
    PCL_ERROR ("[pcl::MultiTSDFMap::getInstanceSurface] no instance with id %u (the map has %zu)\n", id,
               instances_.size ());
    surface.clear ();
    return false;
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

void
pcl::MultiTSDFMap::renderLabels (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                                 std::vector<std::uint32_t>& labels, std::vector<float>* depth_out) const
{
  std::lock_guard<std::mutex> lock (raycaster_mutex_);
  if (!raycaster_ || raycaster_structure_ != structure_version_)
  {
    // The background is rendered too (label 0) so that it occludes instances behind it.
    raycaster_ = std::make_unique<SurfaceRaycaster> ();
    raycaster_->addVolume (background_, 0);
    for (const auto& [id, instance] : instances_)
      raycaster_->addVolume (instance->volume, id);
    raycaster_structure_ = structure_version_;
  }
  raycaster_->update (); // re-meshes only the blocks changed since the last render
  std::vector<float> depth;
  raycaster_->renderDepth (k, camera_to_map, depth, nullptr, &labels);
  if (depth_out)
    *depth_out = std::move (depth);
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
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::setTargetInstance] no instance with id %u (the map has %zu)\n", id,
               instances_.size ());
    return false;
  }
  target_id_ = id;
  return true;
}

bool
pcl::MultiTSDFMap::getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                             std::vector<OccupancyCell>& cells) const
{
  if (!(resolution > 0.f) || !std::isfinite (resolution) || region.isEmpty () || !region.min ().allFinite ()
      || !region.max ().allFinite ())
  {
    PCL_ERROR (
      "[pcl::MultiTSDFMap::getCells] resolution must be positive and the region finite and non-empty\n");
    return false;
  }
  tsl::robin_map<std::uint64_t, OccupancyCell, grasp_envelope::detail::KeyHash>
    merged; // mixing hash: packed keys are regular
  std::vector<OccupancyCell> part;
  if (!background_->getCells (region, resolution, include_unknown, part))
    return false;
  for (const OccupancyCell& c : part)
    merged[packCell (c.index)] = c;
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
      auto it = merged.find (packCell (c.index));
      if (it == merged.end ())
        merged.emplace (packCell (c.index), c);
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
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories (directory, ec);
  if (ec)
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::save] cannot create directory %s: %s\n", directory.c_str (),
               ec.message ().c_str ());
    return false;
  }
  nlohmann::json j;
  j["format"] = kFormat;
  j["background_parameters"] = volumeParametersToJson (parameters_.background);
  j["instance_parameters"] = volumeParametersToJson (parameters_.instance);
  j["label_mode"]
    = parameters_.label_mode == InstanceLabelMode::CONSISTENT_IDS ? "consistent_ids" : "per_frame_segments";
  j["background_label"] = parameters_.background_label;
  j["min_association_iou"] = parameters_.min_association_iou;
  j["association_depth_tolerance"] = parameters_.association_depth_tolerance;
  j["min_segment_pixels"] = parameters_.min_segment_pixels;
  j["next_id"] = next_id_;
  j["background"] = "background.tsdf";
  j["instances"] = nlohmann::json::array ();
  if (!background_->save ((fs::path (directory) / "background.tsdf").string ()))
    return false;
  for (const auto& [id, instance] : instances_)
  {
    const std::string file = "instance_" + std::to_string (id) + ".tsdf";
    if (!instance->volume->save ((fs::path (directory) / file).string ()))
      return false;
    nlohmann::json e;
    e["id"] = id;
    e["file"] = file;
    e["class_votes"] = instance->class_votes;
    e["observations"] = instance->observations;
    e["observed_pixels"] = instance->observed_pixels;
    if (!instance->point_bounds.isEmpty ())
      e["point_bounds"] = {instance->point_bounds.min ().x (), instance->point_bounds.min ().y (),
                           instance->point_bounds.min ().z (), instance->point_bounds.max ().x (),
                           instance->point_bounds.max ().y (), instance->point_bounds.max ().z ()};
    j["instances"].push_back (e);
  }
  const fs::path json_path = fs::path (directory) / "map.json";
  const fs::path tmp = json_path.string () + ".tmp";
  {
    std::ofstream out (tmp);
    out << j.dump (2) << "\n";
    if (!out)
    {
      PCL_ERROR ("[pcl::MultiTSDFMap::save] cannot write %s\n", tmp.string ().c_str ());
      return false;
    }
  }
  fs::rename (tmp, json_path, ec);
  if (ec)
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::save] cannot rename %s: %s\n", tmp.string ().c_str (),
               ec.message ().c_str ());
    return false;
  }
  return true;
}

pcl::MultiTSDFMap::Ptr
pcl::MultiTSDFMap::load (const std::string& directory, std::string* why)
{
  namespace fs = std::filesystem;
  auto fail = [&] (const std::string& reason) -> Ptr
  {
    if (why)
      *why = reason;
    return nullptr;
  };
  const fs::path json_path = fs::path (directory) / "map.json";
  std::ifstream in (json_path);
  if (!in)
    return fail ("cannot open " + json_path.string ());
  try
  {
    nlohmann::json j;
    in >> j;
    if (j.value ("format", std::string ()) != kFormat)
      return fail (json_path.string () + " is not a " + std::string (kFormat) + " file");
    Parameters p;
    p.background = volumeParametersFromJson (j.at ("background_parameters"));
    p.instance = volumeParametersFromJson (j.at ("instance_parameters"));
    const std::string mode = j.at ("label_mode").get<std::string> ();
    if (mode != "consistent_ids" && mode != "per_frame_segments")
      return fail ("unknown label_mode '" + mode + "'");
    p.label_mode
      = mode == "consistent_ids" ? InstanceLabelMode::CONSISTENT_IDS : InstanceLabelMode::PER_FRAME_SEGMENTS;
    p.background_label = j.at ("background_label").get<std::uint32_t> ();
    p.min_association_iou = j.at ("min_association_iou").get<float> ();
    p.association_depth_tolerance = j.at ("association_depth_tolerance").get<float> ();
    p.min_segment_pixels = j.at ("min_segment_pixels").get<std::size_t> ();
    Ptr map;
    try
    {
      map = std::make_shared<MultiTSDFMap> (p);
    }
    catch (const pcl::PCLException& e)
    {
      return fail (std::string ("invalid parameters in map.json: ") + e.what ());
    }
    auto read_volume = [&] (const std::string& file, const SparseTSDFVolumeParameters& expected,
                            std::string& reason) -> SparseTSDFVolume::Ptr
    {
      std::string inner;
      SparseTSDFVolume::Ptr v = SparseTSDFVolume::load ((fs::path (directory) / file).string (), &inner);
      if (!v)
      {
        reason = file + ": " + inner;
        return nullptr;
      }
      if (std::abs (v->getVoxelSize () - expected.voxel_size) > 1e-7f)
      {
        reason = file + " has voxel size " + std::to_string (v->getVoxelSize ()) + " m but map.json says "
                 + std::to_string (expected.voxel_size) + " m";
        return nullptr;
      }
      return v;
    };
    std::string reason;
    map->background_ = read_volume (j.at ("background").get<std::string> (), p.background, reason);
    if (!map->background_)
      return fail (reason);
    for (const auto& e : j.at ("instances"))
    {
      const std::uint32_t id = e.at ("id").get<std::uint32_t> ();
      if (id == 0 || map->instances_.count (id))
        return fail ("instance id " + std::to_string (id) + " is zero or repeated in map.json");
      auto instance = std::make_shared<ObjectInstance> ();
      instance->id = id;
      instance->volume = read_volume (e.at ("file").get<std::string> (), p.instance, reason);
      if (!instance->volume)
        return fail (reason);
      instance->class_votes = e.at ("class_votes").get<std::map<std::string, std::size_t>> ();
      instance->observations = e.at ("observations").get<std::size_t> ();
      instance->observed_pixels = e.at ("observed_pixels").get<std::size_t> ();
      if (e.contains ("point_bounds"))
      {
        const auto b = e.at ("point_bounds").get<std::vector<float>> ();
        if (b.size () != 6)
          return fail ("point_bounds of instance " + std::to_string (id) + " needs 6 numbers");
        instance->point_bounds
          = Eigen::AlignedBox3f (Eigen::Vector3f (b[0], b[1], b[2]), Eigen::Vector3f (b[3], b[4], b[5]));
      }
      map->instances_[id] = instance;
    }
    ++map->structure_version_;
    map->next_id_
      = std::max<std::uint32_t> (j.at ("next_id").get<std::uint32_t> (),
                                 map->instances_.empty () ? 1 : map->instances_.rbegin ()->first + 1);
    return map;
  }
  catch (const nlohmann::json::exception& e)
  {
    return fail (json_path.string () + " is corrupt: " + e.what ());
  }
}

namespace
{

/** Appends the welded marching-cubes mesh of \a volume, vertices colored \a color. */
void
appendColoredMesh (const pcl::SparseTSDFVolume::ConstPtr& volume, const Eigen::Vector3i& color,
                   pcl::PointCloud<pcl::PointXYZRGBNormal>& vertices, std::vector<pcl::Vertices>& polygons)
{
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v, n;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t, &n);
  const auto offset = static_cast<std::uint32_t> (vertices.size ());
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    pcl::PointXYZRGBNormal p;
    p.getVector3fMap () = v[i];
    p.getNormalVector3fMap () = n[i];
    p.r = static_cast<std::uint8_t> (color[0]);
    p.g = static_cast<std::uint8_t> (color[1]);
    p.b = static_cast<std::uint8_t> (color[2]);
    p.a = 255;
    p.curvature = 0.f;
    vertices.push_back (p);
  }
  for (const Eigen::Vector3i& tri : t)
  {
    pcl::Vertices poly;
    poly.vertices
      = {offset + static_cast<std::uint32_t> (tri[0]), offset + static_cast<std::uint32_t> (tri[1]),
         offset + static_cast<std::uint32_t> (tri[2])};
    polygons.push_back (std::move (poly));
  }
}

void
finishMesh (pcl::PointCloud<pcl::PointXYZRGBNormal>& vertices, std::vector<pcl::Vertices>& polygons,
            pcl::PolygonMesh& mesh)
{
  vertices.width = static_cast<std::uint32_t> (vertices.size ());
  vertices.height = 1;
  pcl::toPCLPointCloud2 (vertices, mesh.cloud);
  mesh.polygons = std::move (polygons);
}

} // namespace

bool
pcl::MultiTSDFMap::getInstanceMesh (std::uint32_t id, pcl::PolygonMesh& mesh) const
{
  mesh = pcl::PolygonMesh ();
  const auto it = instances_.find (id);
  if (it == instances_.end ())
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::getInstanceMesh] no instance with id %u (the map has %zu)\n", id,
               instances_.size ());
    return false;
  }
  pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  appendColoredMesh (it->second->volume, instanceColor (id), vertices, polygons);
  finishMesh (vertices, polygons, mesh);
  return true;
}

void
pcl::MultiTSDFMap::getColoredMesh (pcl::PolygonMesh& mesh, bool with_background) const
{
  pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  if (with_background)
    appendColoredMesh (background_, instanceColor (0), vertices, polygons);
  for (const auto& [id, instance] : instances_)
    appendColoredMesh (instance->volume, instanceColor (id), vertices, polygons);
  finishMesh (vertices, polygons, mesh);
}

bool
pcl::MultiTSDFMap::saveColoredMesh (const std::string& path, bool with_background) const
{
  pcl::PolygonMesh mesh;
  getColoredMesh (mesh, with_background);
  if (mesh.polygons.empty ())
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::saveColoredMesh] the map has no surface to write to %s\n", path.c_str ());
    return false;
  }
  return saveMesh (path, mesh);
}

bool
pcl::MultiTSDFMap::saveInstanceMeshes (const std::string& directory) const
{
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories (directory, ec);
  if (ec)
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::saveInstanceMeshes] cannot create directory %s: %s\n", directory.c_str (),
               ec.message ().c_str ());
    return false;
  }
  for (const auto& entry : instances_)
  {
    pcl::PolygonMesh mesh;
    getInstanceMesh (entry.first, mesh);
    const std::string path
      = (fs::path (directory) / ("instance_" + std::to_string (entry.first) + ".ply")).string ();
    if (!saveMesh (path, mesh))
      return false;
  }
  return true;
}

std::size_t
pcl::MultiTSDFMap::memoryUsage () const
{
  std::size_t bytes = background_->memoryUsage ();
  for (const auto& entry : instances_)
    bytes += entry.second->volume->memoryUsage ();
  return bytes;
}

Eigen::Vector3i
pcl::MultiTSDFMap::instanceColor (std::uint32_t id)
{
  if (id == 0)
    return {160, 160, 160};
  // Hues spaced by the golden angle: neighbouring ids get distinct colors.
  const float h = std::fmod (id * 0.61803398875f, 1.f) * 6.f;
  const float s = 0.75f, v = 0.95f;
  const int sector = static_cast<int> (h) % 6;
  const float frac = h - std::floor (h);
  const float pv = v * (1 - s), q = v * (1 - s * frac), t = v * (1 - s * (1 - frac));
  float rgb[6][3] = {{v, t, pv}, {q, v, pv}, {pv, v, t}, {pv, q, v}, {t, pv, v}, {v, pv, q}};
  return {static_cast<int> (255 * rgb[sector][0]), static_cast<int> (255 * rgb[sector][1]),
          static_cast<int> (255 * rgb[sector][2])};
}

bool
pcl::MultiTSDFMap::saveColoredSurface (const std::string& path) const
{
  pcl::PointCloud<pcl::PointXYZL> surface;
  getSurfaceCloud (surface);
  pcl::PointCloud<pcl::PointXYZRGB> colored;
  colored.reserve (surface.size ());
  for (const auto& p : surface)
  {
    const Eigen::Vector3i c = instanceColor (p.label == parameters_.background_label ? 0 : p.label);
    pcl::PointXYZRGB q (static_cast<std::uint8_t> (c[0]), static_cast<std::uint8_t> (c[1]),
                        static_cast<std::uint8_t> (c[2]));
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    colored.push_back (q);
  }
  colored.width = static_cast<std::uint32_t> (colored.size ());
  colored.height = 1;
  const std::string ext = std::filesystem::path (path).extension ().string ();
  int rc = -1;
  if (colored.empty ())
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::saveColoredSurface] the map has no surface to write\n");
    return false;
  }
  if (ext == ".pcd")
    rc = pcl::io::savePCDFileBinary (path, colored);
  else if (ext == ".ply")
    rc = pcl::io::savePLYFileBinary (path, colored);
  else
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::saveColoredSurface] unknown extension '%s' (use .pcd or .ply)\n",
               ext.c_str ());
    return false;
  }
  if (rc != 0)
  {
    PCL_ERROR ("[pcl::MultiTSDFMap::saveColoredSurface] cannot write %s\n", path.c_str ());
    return false;
  }
  return true;
}

#define PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT(T)                                                               \
  template void pcl::MultiTSDFMap::setInputCloud<T> (const pcl::PointCloud<T>::ConstPtr&);
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZ)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_MULTI_TSDF_INPUT (pcl::PointXYZL)
