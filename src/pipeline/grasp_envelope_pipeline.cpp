#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>
#include <pcl_grasp_envelope/pipeline/grasp_envelope_pipeline.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/exceptions.h>
#include <pcl/filters/voxel_grid.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;

namespace
{

using Clock = std::chrono::steady_clock;

double
millisecondsSince (Clock::time_point start)
{
  return std::chrono::duration<double, std::milli> (Clock::now () - start).count ();
}

/** A shared_ptr that does not own: for handing a volume owned by a MultiTSDFMap to TSDFMesher
 * while the map outlives the mesher. */
pcl::SparseTSDFVolume::ConstPtr
borrow (const pcl::SparseTSDFVolume& volume)
{
  return pcl::SparseTSDFVolume::ConstPtr (&volume, [] (const pcl::SparseTSDFVolume*) {});
}

/** Appends the welded mesh of \a volume to the vertex cloud / polygons with \a label and \a rgb. */
void
appendMesh (const pcl::SparseTSDFVolume::ConstPtr& volume, std::uint32_t label, const Eigen::Vector3i& rgb,
            pcl::PointCloud<pcl::PointXYZRGBL>& vertices, std::vector<pcl::Vertices>& polygons)
{
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t);
  const auto base = static_cast<std::uint32_t> (vertices.size ());
  for (const auto& p : v)
  {
    pcl::PointXYZRGBL q;
    q.x = p.x ();
    q.y = p.y ();
    q.z = p.z ();
    q.r = static_cast<std::uint8_t> (rgb.x ());
    q.g = static_cast<std::uint8_t> (rgb.y ());
    q.b = static_cast<std::uint8_t> (rgb.z ());
    q.a = 255;
    q.label = label;
    vertices.push_back (q);
  }
  for (const auto& tri : t)
  {
    pcl::Vertices poly;
    poly.vertices
      = {base + static_cast<std::uint32_t> (tri.x ()), base + static_cast<std::uint32_t> (tri.y ()),
         base + static_cast<std::uint32_t> (tri.z ())};
    polygons.push_back (std::move (poly));
  }
}

void
finishObject (pcl::PipelineObject& o)
{
  o.bounds.setEmpty ();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
  for (const auto& p : *o.surface)
  {
    o.bounds.extend (p.getVector3fMap ());
    sum += p.getVector3fMap ().cast<double> ();
  }
  if (!o.surface->empty ())
    o.centroid = (sum / static_cast<double> (o.surface->size ())).cast<float> ();
}

std::string
objectIdList (const std::vector<pcl::PipelineObject>& objects)
{
  std::ostringstream s;
  for (std::size_t i = 0; i < objects.size (); ++i)
    s << (i ? ", " : "") << objects[i].id;
  return s.str ();
}

} // namespace

// --------------------------------------------------------------------------- result helpers

const pcl::PipelineObject*
pcl::GraspEnvelopePipelineResult::object (std::uint32_t id) const
{
  for (const auto& o : objects)
    if (o.id == id)
      return &o;
  return nullptr;
}

double
pcl::GraspEnvelopePipelineResult::totalMs () const
{
  double total = 0.0;
  for (const auto& s : stages)
    total += s.ms;
  return total;
}

int
pcl::objectNearestViewingAxes (const std::vector<PipelineObject>& objects,
                               const std::vector<Eigen::Isometry3f>& camera_poses)
{
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity ();
  for (std::size_t i = 0; i < objects.size (); ++i)
  {
    double sum = 0.0;
    int n = 0;
    for (const auto& pose : camera_poses)
    {
      const Eigen::Vector3f eye = pose.translation ();
      const Eigen::Vector3f axis = pose.linear ().col (2).normalized ();
      const Eigen::Vector3f d = objects[i].centroid - eye;
      const float along = d.dot (axis);
      if (!(along > 0.f))
        continue;
      sum += (d - along * axis).norm ();
      ++n;
    }
    // Objects behind every camera rank last, by distance to the first camera.
    const double cost = n > 0
                          ? sum / n
                          : 1e6
                              + (camera_poses.empty ()
                                   ? objects[i].centroid.norm ()
                                   : (objects[i].centroid - camera_poses.front ().translation ()).norm ());
    if (cost < best_cost)
    {
      best_cost = cost;
      best = static_cast<int> (i);
    }
  }
  return best;
}

// ------------------------------------------------------------------------ collision map cache

pcl::CollisionMap::ConstPtr
pcl::GraspEnvelopePipeline::obtainCollisionMap (const GripperModel& gripper,
                                                const GraspEnvelopePrimitive& primitive, float resolution,
                                                const std::string& cache_directory, std::string* origin,
                                                std::string* why)
{
  std::string path;
  if (!cache_directory.empty ())
  {
    // The name identifies gripper geometry, grid and resolution; load() checks them again.
    char name[160];
    const std::uint64_t grid_hash = std::hash<std::string> () (primitive.getParameterSignature ());
    std::snprintf (name, sizeof (name), "collision_map_%s_%gmm_%016llx_%08llx.gecm",
                   primitive.getTypeName ().c_str (), static_cast<double> (resolution) * 1000.0,
                   static_cast<unsigned long long> (gripper.parameterHash ()),
                   static_cast<unsigned long long> (grid_hash & 0xffffffffULL));
    path = (fs::path (cache_directory) / name).string ();
    std::error_code ec;
    if (fs::exists (path, ec))
    {
      auto map = std::make_shared<CollisionMap> ();
      if (map->load (path, gripper, primitive, resolution))
      {
        if (origin)
          *origin = "cache " + path;
        return map;
      }
      PCL_WARN ("[pcl::GraspEnvelopePipeline] ignoring the cached collision map %s (%s); precomputing it\n",
                path.c_str (), map->getLastError ().c_str ());
    }
  }
  CollisionMapPrecompute pre;
  pre.setGripper (gripper);
  GraspEnvelopePrimitive grid = primitive;
  grid.setPose (Eigen::Isometry3f::Identity ());
  pre.setPrimitive (grid);
  pre.setResolution (resolution);
  auto map = std::make_shared<CollisionMap> ();
  if (!pre.compute (*map))
  {
    if (why)
      *why = "cannot precompute the collision map for gripper " + gripper.getName () + " at "
             + std::to_string (resolution) + " m";
    return nullptr;
  }
  if (origin)
    *origin = "precomputed";
  if (!path.empty ())
  {
    std::error_code ec;
    fs::create_directories (cache_directory, ec);
    // Write beside and rename, so concurrent runs never read a half-written file.
    const std::string tmp = path + ".tmp"
                            + std::to_string (std::hash<std::string> () (
                              path + std::to_string (Clock::now ().time_since_epoch ().count ())));
    if (!ec && map->save (tmp))
    {
      fs::rename (tmp, path, ec);
      if (!ec && origin)
        *origin = "precomputed, cached in " + path;
    }
    if (ec || !fs::exists (path))
    {
      fs::remove (tmp, ec);
      PCL_WARN ("[pcl::GraspEnvelopePipeline] could not cache the collision map in %s\n",
                cache_directory.c_str ());
    }
  }
  return map;
}

// ------------------------------------------------------------------------------ the pipeline

bool
pcl::GraspEnvelopePipeline::fail (const std::string& reason)
{
  last_error_ = reason;
  return false;
}

bool
pcl::GraspEnvelopePipeline::compute (FrameSource& source, GraspEnvelopePipelineResult& result)
{
  last_error_.clear ();
  result = GraspEnvelopePipelineResult ();
  const Parameters& P = parameters_;
  std::string why;
  if (!(P.resolution > 0.f) || !(P.object_voxel_size > 0.f))
    return fail ("the resolution and the object voxel size must be positive");
  if (!P.gripper.isValid (&why))
    return fail ("invalid gripper: " + why);
  if (P.max_envelopes == 0)
    return fail ("the number of envelopes must be at least 1");
  auto stage = [&result] (const std::string& name, Clock::time_point start) {
    result.stages.push_back ({name, millisecondsSince (start)});
  };

  // -------------------------------------------------------------- source and fusion
  auto t = Clock::now ();
  if (!source.open ())
    return fail (source.getLastError ());
  stage ("open source", t);
  result.labelled = P.use_instance_labels && source.hasInstanceLabels ();
  result.has_poses = source.hasPoses ();
  if (!result.has_poses)
    PCL_WARN ("[pcl::GraspEnvelopePipeline] %s has no camera poses: taking the camera as static (map frame = "
              "camera frame)\n",
              source.describe ().c_str ());

  MultiTSDFMap::Ptr multi;
  SparseTSDFVolume::Ptr volume;
  SparseTSDFVolumeParameters background;
  background.voxel_size = P.resolution;
  background.truncation_distance = 4.f * P.resolution;
  background.max_depth = P.max_depth;
  if (result.labelled)
  {
    MultiTSDFMapParameters mp;
    mp.background = background;
    mp.instance = background;
    mp.instance.voxel_size = P.object_voxel_size;
    mp.instance.truncation_distance = 4.f * P.object_voxel_size;
    mp.label_mode = InstanceLabelMode::CONSISTENT_IDS;
    try
    {
      multi.reset (new MultiTSDFMap (mp));
    }
    catch (const pcl::PCLException& e)
    {
      return fail (std::string ("invalid map settings: ") + e.detailedMessage ());
    }
  }
  else
  {
    try
    {
      volume.reset (new SparseTSDFVolume (background));
    }
    catch (const pcl::PCLException& e)
    {
      return fail (std::string ("invalid map settings: ") + e.detailedMessage ());
    }
  }

  double read_ms = 0.0, fuse_ms = 0.0;
  std::size_t fused = 0, skipped = 0;
  SensorFrame frame;
  std::string first_skip;
  for (;;)
  {
    auto tr = Clock::now ();
    if (!source.next (frame))
    {
      if (!source.getLastError ().empty ())
        return fail (source.getLastError ());
      break;
    }
    read_ms += millisecondsSince (tr);
    ++result.num_frames;
    auto tf = Clock::now ();
    const Eigen::Isometry3f pose = frame.has_pose ? frame.camera_to_map : Eigen::Isometry3f::Identity ();
    bool ok;
    if (multi)
    {
      multi->setInputCloud<pcl::PointXYZRGBL> (frame.cloud);
      multi->setIntrinsics (frame.intrinsics);
      multi->setSensorPose (pose);
      ok = multi->integrate ();
    }
    else
    {
      volume->setInputCloud<pcl::PointXYZRGBL> (frame.cloud);
      volume->setIntrinsics (frame.intrinsics);
      volume->setSensorPose (pose);
      ok = volume->integrate ();
    }
    fuse_ms += millisecondsSince (tf);
    if (ok)
    {
      ++fused;
      result.camera_poses.push_back (pose);
    }
    else
    {
      ++skipped;
      if (first_skip.empty ())
        first_skip = frame.source_path;
    }
    if (progress_)
      progress_ (result.num_frames, source.size ());
  }
  result.stages.push_back ({"read frames", read_ms});
  result.stages.push_back ({"fuse", fuse_ms});
  if (result.num_frames == 0)
    return fail ("no frames: " + source.describe () + " delivered none");
  if (fused == 0)
    return fail ("none of the " + std::to_string (result.num_frames) + " frames of " + source.describe ()
                 + " could be fused (e.g. " + first_skip + ": no valid depth in range or bad intrinsics)");
  if (skipped > 0)
    PCL_WARN ("[pcl::GraspEnvelopePipeline] %zu of %zu frames could not be fused (first: %s)\n", skipped,
              result.num_frames, first_skip.c_str ());

  // ------------------------------------------------------------------------- mesh
  t = Clock::now ();
  {
    pcl::PointCloud<pcl::PointXYZRGBL> vertices;
    std::vector<pcl::Vertices> polygons;
    if (multi)
    {
      appendMesh (borrow (multi->getBackground ()), 0, MultiTSDFMap::instanceColor (0), vertices, polygons);
      for (const std::uint32_t id : multi->getInstanceIds ())
        appendMesh (multi->getInstance (id)->volume, id, MultiTSDFMap::instanceColor (id), vertices,
                    polygons);
    }
    else
      appendMesh (volume, 0, Eigen::Vector3i (170, 170, 170), vertices, polygons);
    result.mesh.reset (new pcl::PolygonMesh);
    pcl::toPCLPointCloud2 (vertices, result.mesh->cloud);
    result.mesh->polygons = std::move (polygons);
  }
  stage ("mesh", t);

  // --------------------------------------------------------------- objects and up
  t = Clock::now ();
  result.up = P.up.normalized ();
  std::vector<Eigen::Vector3f> plane_normals;
  if (multi)
  {
    for (const std::uint32_t id : multi->getInstanceIds ())
    {
      PipelineObject o;
      o.id = id;
      o.surface.reset (new pcl::PointCloud<pcl::PointXYZ>);
      if (!multi->getInstanceSurface (id, *o.surface) || o.surface->size () < 10)
        continue;
      finishObject (o);
      result.objects.push_back (std::move (o));
    }
    if (!result.has_poses)
    {
      // The support is the largest plane of the background.
      pcl::PointCloud<pcl::PointXYZ>::Ptr bg (new pcl::PointCloud<pcl::PointXYZ>);
      grasp_envelope::detail::extractSurfacePoints (multi->getBackground (), *bg);
      UnlabelledInstanceSegmentation<pcl::PointXYZ> seg;
      seg.setInputCloud (bg);
      InstanceSegmentation s;
      if (!bg->empty () && seg.segment (s) && !s.planes.empty ())
        plane_normals.push_back (s.planes.front ().head<3> ());
    }
  }
  else
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
    grasp_envelope::detail::extractSurfacePoints (*volume, *surface);
    if (surface->empty ())
      return fail ("the fused map has no surface");
    UnlabelledInstanceSegmentation<pcl::PointXYZ> seg;
    seg.setInputCloud (surface);
    if (result.has_poses)
      seg.setUpVector (result.up);
    seg.setRemoveBelowFirstPlane (true);
    seg.setPlaneDistanceThreshold (1.5f * P.resolution);
    seg.setClusterTolerance (2.f * P.resolution);
    seg.setClusterSizeLimits (30, std::numeric_limits<std::size_t>::max () >> 1);
    InstanceSegmentation s;
    if (!seg.segment (s))
      return fail ("segmentation of the fused surface failed: " + seg.getErrorMessage ());
    if (!s.planes.empty ())
      plane_normals.push_back (s.planes.front ().head<3> ());
    for (std::size_t c = 0; c < s.clusters.size (); ++c)
    {
      PipelineObject o;
      o.id = static_cast<std::uint32_t> (c + 1);
      o.surface.reset (new pcl::PointCloud<pcl::PointXYZ>);
      pcl::copyPointCloud (*surface, s.clusters[c], *o.surface);
      finishObject (o);
      result.objects.push_back (std::move (o));
    }
  }
  if (!result.has_poses && !plane_normals.empty ())
  {
    // Plane normals are oriented towards the viewpoint, the camera at the map origin: up.
    result.up = plane_normals.front ().normalized ();
  }
  if (result.objects.empty ())
    return fail (
      std::string ("no objects found in the fused map of ") + source.describe ()
      + (multi ? " (no labelled instance has a surface)" : " (nothing left above the support plane)"));

  // ------------------------------------------------------------------ target choice
  const PipelineObject* target = nullptr;
  switch (P.target_selection)
  {
  case TargetSelection::LABEL:
    if (!multi)
      return fail ("--target-label needs a source with instance labels; " + source.describe ()
                   + " has none (its objects are clusters " + objectIdList (result.objects)
                   + "; use --target-near x y z)");
    target = result.object (P.target_label);
    if (!target)
      return fail ("target label " + std::to_string (P.target_label) + " not found; the map's objects are "
                   + objectIdList (result.objects));
    break;
  case TargetSelection::NEAR_POINT:
  {
    float best = std::numeric_limits<float>::infinity ();
    for (const auto& o : result.objects)
      for (const auto& p : *o.surface)
      {
        const float d = (p.getVector3fMap () - P.target_point).norm ();
        if (d < best)
        {
          best = d;
          target = &o;
        }
      }
    if (!target || best > P.target_search_radius)
    {
      std::ostringstream s;
      s << "no object near (" << P.target_point.x () << ", " << P.target_point.y () << ", "
        << P.target_point.z () << "): the nearest object surface is " << best << " m away (search radius "
        << P.target_search_radius << " m)";
      return fail (s.str ());
    }
    break;
  }
  case TargetSelection::SCENE_CENTRE:
  default:
  {
    const int i = objectNearestViewingAxes (result.objects, result.camera_poses);
    target = &result.objects[static_cast<std::size_t> (i)];
    break;
  }
  }
  result.target_id = target->id;
  stage ("objects + target", t);

  // -------------------------------------------------------------------- primitive fit
  t = Clock::now ();
  TargetPrimitiveFitting<pcl::PointXYZ> fitting;
  fitting.setInputCloud (target->surface);
  fitting.setUpVector (result.up);
  fitting.setDistanceThreshold (std::max (0.005f, 0.5f * P.object_voxel_size));
  if (!fitting.compute (result.target))
    return fail ("cannot fit a primitive to object " + std::to_string (target->id) + ": "
                 + fitting.getErrorMessage ());
  result.primitive = GraspEnvelopePrimitive (
    result.target.shape == PrimitiveShape::SPHERE ? PrimitiveShape::SPHERE : PrimitiveShape::CYLINDER);
  result.primitive.setPose (result.target.pose);
  stage ("fit primitive", t);

  // ------------------------------------------------------------------- collision map
  t = Clock::now ();
  CollisionMap::ConstPtr map = obtainCollisionMap (P.gripper, result.primitive, P.resolution,
                                                   P.cache_directory, &result.collision_map_origin, &why);
  if (!map)
    return fail (why);
  stage ("collision map", t);

  // ---------------------------------------------------------------------- estimation
  t = Clock::now ();
  GraspEnvelopeEstimation<pcl::PointXYZ> estimation;
  OccupancySource::ConstPtr occupancy;
  if (multi)
  {
    if (!multi->setTargetInstance (target->id))
      return fail ("the map has no instance " + std::to_string (target->id));
    occupancy = multi;
  }
  else
  {
    auto marking = std::make_shared<TargetMarkingOccupancySource> (volume);
    std::vector<Eigen::Vector3f> points;
    points.reserve (target->surface->size ());
    for (const auto& p : *target->surface)
      points.push_back (p.getVector3fMap ());
    marking->setTargetPoints (points);
    occupancy = marking;
  }
  estimation.setOccupancySource (occupancy);
  estimation.setPrimitive (result.primitive);
  estimation.setCollisionMap (map);
  estimation.setGripper (P.gripper);
  estimation.setMaxEnvelopes (P.max_envelopes);
  estimation.setUnknownPolicy (P.palm_unknown_occupied, P.fingers_unknown_occupied);
  if (!estimation.compute (result.envelopes))
    return fail ("grasp envelope estimation failed: " + estimation.getLastError ());
  result.valid_samples = estimation.getValidCount ();
  result.occupancy_ms = estimation.getTiming ().cells_ms;
  result.collision_ms = estimation.getTiming ().collision_ms;
  result.cells_in_reach = estimation.getTiming ().pass.cells_in_reach;
  result.target_cells = estimation.getTiming ().pass.target_cells;
  result.box_search_ms = estimation.getTiming ().box_search_ms;
  if (result.envelopes.size () < P.max_envelopes)
    result.reason = estimation.getNoEnvelopeReason ();
  stage ("envelopes", t);
  return true;
}
