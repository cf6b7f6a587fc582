#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace pcl
{

class SurfaceRaycaster;

/** \brief How the labels of the input frames name object instances. */
enum class InstanceLabelMode : std::uint8_t
{
  /** Label = instance id, the same in every frame (e.g. a tracker or ground truth). */
  CONSISTENT_IDS = 0,
  /** Labels are segment ids of this frame only (e.g. a per-frame instance segmentation);
   * each segment is associated to the existing instance whose rendered label image
   * overlaps it most, or becomes a new instance. */
  PER_FRAME_SEGMENTS = 1
};

/** \brief Settings of a MultiTSDFMap. */
struct MultiTSDFMapParameters
{
  /** \brief The background (environment) map: coarse. */
  SparseTSDFVolumeParameters background = makeVolume (0.01f, 0.04f);
  /** \brief Each object instance's map: fine. */
  SparseTSDFVolumeParameters instance = makeVolume (0.005f, 0.02f);
  InstanceLabelMode label_mode = InstanceLabelMode::CONSISTENT_IDS;
  /** \brief Label value meaning "no object" (background pixels). */
  std::uint32_t background_label = 0;
  /** \brief Per-frame mode: a segment joins an instance when their intersection over union
   * in the image (pixels where the instance is rendered within depth_tolerance of the
   * measured depth) reaches this; else it starts a new instance. */
  float min_association_iou = 0.25f;
  /** \brief Per-frame mode: rendered and measured depth must agree within this (metres) for
   * a pixel to count as overlap. */
  float association_depth_tolerance = 0.03f;
  /** \brief Segments with fewer pixels start no new instance (they only carve free space in
   * the background); an existing instance still takes them. */
  std::size_t min_segment_pixels = 50;

  static SparseTSDFVolumeParameters makeVolume (float voxel_size, float truncation)
  {
    SparseTSDFVolumeParameters p;
    p.voxel_size = voxel_size;
    p.truncation_distance = truncation;
    return p;
  }
};

/** \brief One object in a MultiTSDFMap: its own fine TSDF and bookkeeping (panoptic-mapping
 * style submap). */
struct ObjectInstance
{
  using Ptr = std::shared_ptr<ObjectInstance>;
  using ConstPtr = std::shared_ptr<const ObjectInstance>;

  std::uint32_t id = 0;         ///< instance id (never 0)
  SparseTSDFVolume::Ptr volume; ///< the object's map (map frame)
  /** \brief Votes for class names (one per frame in which the segment carried a class). */
  std::map<std::string, std::size_t> class_votes;
  std::size_t observations = 0;    ///< frames in which the instance was integrated
  std::size_t observed_pixels = 0; ///< pixels integrated over all frames
  /** \brief Bounds (map frame) of the points integrated into the instance. */
  Eigen::AlignedBox3f point_bounds;

  /** \brief The class with most votes ("" without votes; ties: alphabetical first). */
  std::string classLabel () const;
};

/** \brief What integrate() did with the segments of the last frame. */
struct FrameAssociation
{
  std::map<std::uint32_t, std::uint32_t> segment_to_instance; ///< label → instance id
  std::vector<std::uint32_t> new_instances;                   ///< ids created by the frame
  std::map<std::uint32_t, float> segment_iou;                 ///< per-frame mode: IoU of the match
  std::vector<std::uint32_t> ignored_segments;                ///< too small for a new instance
};

/** \brief A semantic map: a coarse background SparseTSDFVolume plus one fine SparseTSDFVolume per object
 * instance (submaps as objects in a thin container).
 *
 * Integration (setInputCloud / setInputLabels, setIntrinsics, setSensorPose, integrate):
 * each labelled pixel goes to its instance's map (through a crop of the image around the
 * instance's pixels, so an instance costs in proportion to its image area); background
 * pixels go to the background map; object pixels also carve free space in the background
 * (SparseTSDFVolume carve-only pixels), so the background never grows surfaces inside objects.
 *
 * Occupancy (OccupancySource, for GraspEnvelopeEstimation): with setTargetInstance(id), a
 * cell occupied in that instance's map is Target, in any other instance's map OtherObject,
 * in the background map Background (priority in that order); a cell is Unknown when the
 * background has not observed it and no instance map has observed it free.
 *
 * Queries are const and thread-safe; integrate() must not run concurrently with them.
 */
class MultiTSDFMap : public OccupancySource
{
public:
  using Ptr = std::shared_ptr<MultiTSDFMap>;
  using ConstPtr = std::shared_ptr<const MultiTSDFMap>;
  using Parameters = MultiTSDFMapParameters;

  /** \brief Throws pcl::BadArgumentException for invalid volume parameters or thresholds. */
  explicit MultiTSDFMap (const Parameters& parameters = Parameters ());
  ~MultiTSDFMap () override;
  MultiTSDFMap (const MultiTSDFMap&) = delete;
  MultiTSDFMap& operator= (const MultiTSDFMap&) = delete;

  const Parameters& getParameters () const { return parameters_; }

  // ------------------------------------------------------------------ integration input
  /** \brief Organized cloud in the camera optical frame (metres; NaN points have no depth).
   * When PointT has a label field (PointXYZL, PointXYZRGBL) it gives the labels, unless
   * setInputLabels() is called after. */
  template <typename PointT> void setInputCloud (const typename pcl::PointCloud<PointT>::ConstPtr& cloud);

  /** \brief A label image (row-major, \a width × \a height) for the current input; must
   * match its size (integrate() says so otherwise). */
  void setInputLabels (const std::vector<std::uint32_t>& labels, int width, int height);

  /** \brief Class names of this frame's segments (label → class), voted into the instances
   * they are associated with. Cleared by integrate(). */
  void setSegmentClasses (const std::map<std::uint32_t, std::string>& classes) { segment_classes_ = classes; }

  /** \brief Intrinsics of the input; without them they are estimated from the cloud. */
  void setIntrinsics (const CameraIntrinsics& intrinsics)
  {
    intrinsics_ = intrinsics;
    has_intrinsics_ = true;
  }

  /** \brief Camera-to-map pose of the input (map frame, metres). */
  void setSensorPose (const Eigen::Isometry3f& camera_to_map) { pose_ = camera_to_map; }

  /** \brief Fuses the input. \return false (PCL_ERROR says why; no map changed) for: no
   * input, no labels (neither in the cloud nor given), labels of the wrong size, an
   * unorganized cloud, missing or mismatched intrinsics, a non-rigid pose, or a frame
   * without valid depth. */
  bool integrate ();

  /** \brief Segment → instance decisions of the last successful integrate(). */
  const FrameAssociation& getLastAssociation () const { return association_; }

  // --------------------------------------------------------------------- instances
  std::size_t numInstances () const { return instances_.size (); }

  /** \brief Ids of all instances, ascending. */
  std::vector<std::uint32_t> getInstanceIds () const;

  /** \brief The instance \a id, or null (with no error: test with hasInstance()). */
  ObjectInstance::ConstPtr getInstance (std::uint32_t id) const;

  bool hasInstance (std::uint32_t id) const { return instances_.count (id) > 0; }

  /** \brief Deletes an instance and its map. \return false when there is none. */
  bool removeInstance (std::uint32_t id);

  const SparseTSDFVolume& getBackground () const { return *background_; }

  /** \brief Which instance's map has \a point_map (map frame) in an occupied voxel; 0 when
   * none. With several, the one whose voxel is nearest the surface (smallest |sdf|). */
  std::uint32_t instanceAt (const Eigen::Vector3f& point_map) const;

  /** \brief Surface points (zero crossings of the signed distance between observed
   * neighbouring voxels) of instance \a id, map frame. \return false when there is no such
   * instance (PCL_ERROR). */
  bool getInstanceSurface (std::uint32_t id, pcl::PointCloud<pcl::PointXYZ>& surface) const;

  /** \brief Surface points of every map: label = instance id, background_label for the
   * background map. */
  void getSurfaceCloud (pcl::PointCloud<pcl::PointXYZL>& surface) const;

  /** \brief Instance labels seen by a camera (row-major, 0 = nothing or background): the
   * label image the maps raycast into the view (Embree, SurfaceRaycaster over the
   * marching-cubes surfaces of all maps; the background occludes), as used for per-frame
   * association. \a depth (if given) gets the rendered depth along the optical axis
   * (metres, NaN for no hit). The meshes are updated incrementally. */
  void renderLabels (const CameraIntrinsics& intrinsics, const Eigen::Isometry3f& camera_to_map,
                     std::vector<std::uint32_t>& labels, std::vector<float>* depth = nullptr) const;

  // ---------------------------------------------------------------- OccupancySource
  /** \brief The instance read as Target by the occupancy queries. \return false (and
   * PCL_ERROR) when there is no such instance; the previous target stays. */
  bool setTargetInstance (std::uint32_t id);
  /** \brief No target: every instance reads as OtherObject. */
  void clearTargetInstance () { target_id_ = 0; }
  std::uint32_t getTargetInstance () const { return target_id_; }

  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<OccupancyCell>& cells) const override;
  CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const override;
  Eigen::AlignedBox3f bounds () const override;

  // ------------------------------------------------------------------- persistence
  /** \brief Writes \a directory/map.json (ids, classes, counts, parameters), background.tsdf
   * and instance_<id>.tsdf (created if needed). \return false with a PCL_ERROR. */
  bool save (const std::string& directory) const;

  /** \brief Reads a directory written by save(); null with the reason in \a why when a file
   * is missing, corrupt or inconsistent with map.json. */
  static Ptr load (const std::string& directory, std::string* why = nullptr);

  /** \brief Writes the surface points of all maps as one cloud (.pcd or .ply) colored by
   * instance (a fixed color per id; the background grey). \return false with a PCL_ERROR. */
  bool saveColoredSurface (const std::string& path) const;

  /** \brief The marching-cubes mesh of instance \a id (map frame), vertices colored
   * instanceColor(id). \return false (PCL_ERROR) when there is no such instance. */
  bool getInstanceMesh (std::uint32_t id, pcl::PolygonMesh& mesh) const;

  /** \brief The meshes of all maps in one pcl::PolygonMesh, vertices colored by instance
   * (the background grey; \a with_background false leaves it out). */
  void getColoredMesh (pcl::PolygonMesh& mesh, bool with_background = true) const;

  /** \brief Writes getColoredMesh() by extension (.ply, .vtk, .pcd: see saveMesh()).
   * \return false with a PCL_ERROR (also for an empty map). */
  bool saveColoredMesh (const std::string& path, bool with_background = true) const;

  /** \brief Writes one mesh file per instance, \a directory/instance_<id>.ply (created if
   * needed). \return false with a PCL_ERROR. */
  bool saveInstanceMeshes (const std::string& directory) const;

  /** \brief Bytes held by all maps (SparseTSDFVolume::memoryUsage() summed). */
  std::size_t memoryUsage () const;

  /** \brief Color of instance \a id in exports (0: background grey). */
  static Eigen::Vector3i instanceColor (std::uint32_t id);

private:
  struct PreparedFrame;
  bool prepareFrame (PreparedFrame& frame, std::string& why) const;
  ObjectInstance::Ptr createInstance (std::uint32_t id);
  void associateSegments (const PreparedFrame& frame, FrameAssociation& association);
  const Eigen::AlignedBox3f& instanceBounds (std::uint32_t id) const;

  Parameters parameters_;
  SparseTSDFVolume::Ptr background_;
  std::map<std::uint32_t, ObjectInstance::Ptr> instances_;
  std::uint32_t next_id_ = 1;
  std::uint32_t target_id_ = 0;

  // Input of the next integrate().
  std::vector<float> input_depth_;
  std::vector<std::uint32_t> input_labels_;
  int input_width_ = 0, input_height_ = 0;
  int labels_width_ = 0, labels_height_ = 0;
  bool has_input_ = false, input_organized_ = false, has_labels_ = false;
  std::map<std::uint32_t, std::string> segment_classes_;
  CameraIntrinsics intrinsics_, estimated_intrinsics_;
  bool has_intrinsics_ = false, has_estimated_intrinsics_ = false;
  Eigen::Isometry3f pose_ = Eigen::Isometry3f::Identity ();
  FrameAssociation association_;

  // Embree label rendering (renderLabels): rebuilt when the set of maps changes, else
  // updated incrementally; guarded so that const renders may run from several threads.
  mutable std::mutex raycaster_mutex_;
  mutable std::unique_ptr<SurfaceRaycaster> raycaster_;
  mutable std::uint64_t raycaster_structure_ = ~std::uint64_t (0);
  std::uint64_t structure_version_ = 0; // bumped when a map is created, removed or replaced

  // Bounds of the instance maps (SparseTSDFVolume::bounds() visits all blocks), see instanceBounds().
  struct CachedBounds
  {
    const SparseTSDFVolume* volume = nullptr;
    std::uint64_t modification = ~std::uint64_t (0);
    Eigen::AlignedBox3f box;
  };
  mutable std::mutex bounds_mutex_;
  mutable std::map<std::uint32_t, CachedBounds> bounds_cache_;
};

namespace grasp_envelope
{
namespace detail
{

/** \brief Zero crossings of the signed distance between observed 6-neighbour voxels of
 * \a volume (linear interpolation), map frame: its surface as points. */
void extractSurfacePoints (const SparseTSDFVolume& volume, pcl::PointCloud<pcl::PointXYZ>& points);

} // namespace detail
} // namespace grasp_envelope

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/tsdf/impl/multi_tsdf_map.hpp>
#endif
