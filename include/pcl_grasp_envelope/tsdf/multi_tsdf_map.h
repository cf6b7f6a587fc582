#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/tsdf/measured_point_set.h>
#include <pcl_grasp_envelope/tsdf/projective_frame.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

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

class InstanceLabelRenderer;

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
  /** \brief How the labels of the input frames name instances. */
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
  /** \brief Each instance keeps its measured points thinned to one per cell of this size
   * (metres; ObjectInstance::measured_points); 0 or less: a quarter of the instance voxel. */
  float measured_point_spacing = 0.f;

  /** \brief Default volume settings with the given voxel size and truncation distance
   * (metres). */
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
  using Ptr = std::shared_ptr<ObjectInstance>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const ObjectInstance>; ///< shared pointer to const

  std::uint32_t id = 0;         ///< instance id (never 0)
  SparseTSDFVolume::Ptr volume; ///< the object's map (map frame)
  /** \brief Votes for class names (one per frame in which the segment carried a class). */
  std::map<std::string, std::size_t> class_votes;
  std::size_t observations = 0;    ///< frames in which the instance was integrated
  std::size_t observed_pixels = 0; ///< pixels integrated over all frames
  /** \brief Bounds (map frame) of the points integrated into the instance. */
  Eigen::AlignedBox3f point_bounds;
  /** \brief The measured points of the pixels integrated into the instance (map frame),
   * thinned (MultiTSDFMapParameters::measured_point_spacing). */
  MeasuredPointSet measured_points;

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
 * Integration (integrate() a ProjectiveFrame with labels, or setInputCloud / setInputLabels,
 * setIntrinsics, setSensorPose, integrate()): the frame's segments are first associated with
 * instances (associateSegments(), segment_association.h); each labelled pixel then goes to its
 * instance's map (through a crop of the image around the instance's pixels, so an instance
 * costs in proportion to its image area); background pixels go to the background map; object
 * pixels also carve free space in the background (ProjectiveFrame::carve_only), so the
 * background never grows surfaces inside objects.
 *
 * Occupancy (OccupancySource, for GraspEnvelopeEstimation): with setTargetInstance(id), a
 * cell occupied in that instance's map is Target, in any other instance's map OtherObject,
 * in the background map Background (priority in that order); a cell is Unknown when the
 * background has not observed it free and no instance map has observed it free. Every
 * measured point of every fused frame keeps its cell occupied (the evidence voxels of
 * SparseTSDFVolume), with the label of the map its pixel went to: the instance it was
 * associated with, or the background.
 *
 * Label rendering: InstanceLabelRenderer; meshes and colored exports:
 * multi_tsdf_map_export.h; the files behind save() and load(): multi_tsdf_map_io.h.
 *
 * Queries are const and thread-safe; integrate() must not run concurrently with them.
 */
class MultiTSDFMap : public OccupancySource
{
public:
  using Ptr = std::shared_ptr<MultiTSDFMap>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const MultiTSDFMap>; ///< shared pointer to const
  using Parameters = MultiTSDFMapParameters;            ///< settings fixed at construction

  /** \brief Throws pcl::BadArgumentException for invalid volume parameters or thresholds. */
  explicit MultiTSDFMap (const Parameters& parameters = Parameters ());
  ~MultiTSDFMap () override;
  MultiTSDFMap (const MultiTSDFMap&) = delete;
  MultiTSDFMap& operator= (const MultiTSDFMap&) = delete;

  /** \brief The settings (replaced only by load() and swap()). */
  const Parameters& getParameters () const { return parameters_; }

  // ------------------------------------------------------------------ integration input
  /** \brief Fuses \a frame, which must carry labels (ProjectiveFrame::labels, named as
   * Parameters::label_mode says): the one input path (the setters below fill a
   * ProjectiveFrame and call it). Pixels of the frame's carve-only mask carve the background
   * and join no instance; RGB reaches the maps that keep color. The class names given by
   * setSegmentClasses() are voted into the instances and cleared.
   * \param[in] frame depth and labels with intrinsics and camera-to-map pose
   * \return false, with the reason logged and in getLastError() (no map changed), for a frame
   * that fails ProjectiveFrame::isValid(), has no labels or no valid depth, or that the
   * background map rejects. */
  bool integrate (const ProjectiveFrame& frame);

  /** \brief Organized cloud in the camera optical frame (metres; NaN points have no depth).
   * When PointT has a label field (PointXYZL, PointXYZRGBL) it gives the labels, unless
   * setInputLabels() is called after.
   *
   * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL
   * and pcl::PointXYZL. */
  template <typename PointT> void setInputCloud (const std::shared_ptr<const pcl::PointCloud<PointT>>& cloud);

  /** \brief The same for a cloud held by non-const pointer (the point type is deduced:
   * `setInputCloud (cloud)`). */
  template <typename PointT> void setInputCloud (const std::shared_ptr<pcl::PointCloud<PointT>>& cloud)
  {
    setInputCloud (std::shared_ptr<const pcl::PointCloud<PointT>> (cloud));
  }

  /** \brief A label image for the current input; must match its size (integrate() says so
   * otherwise).
   * \param[in] labels width × height labels, row-major
   * \param[in] width label image width, pixels
   * \param[in] height label image height, pixels */
  void setInputLabels (const std::vector<std::uint32_t>& labels, int width, int height);

  /** \brief Class names of the next frame's segments (label → class), voted into the
   * instances they are associated with. Cleared by a successful integrate(). */
  void setSegmentClasses (const std::map<std::uint32_t, std::string>& classes) { segment_classes_ = classes; }

  /** \brief Intrinsics of the input; without them they are estimated from the cloud. */
  void setIntrinsics (const CameraIntrinsics& intrinsics)
  {
    intrinsics_ = intrinsics;
    has_intrinsics_ = true;
  }

  /** \brief Camera-to-map pose of the input (map frame, metres). */
  void setSensorPose (const Eigen::Isometry3f& camera_to_map) { pose_ = camera_to_map; }

  /** \brief Fuses the input given by the setters (integrate(const ProjectiveFrame&)).
   * \return false, with the reason logged and in getLastError() (no map changed), for: no
   * input, no labels (neither in the cloud nor given), labels of the wrong size, an
   * unorganized cloud, missing intrinsics, and every failure of
   * integrate(const ProjectiveFrame&). */
  bool integrate ();

  /** \brief Why the last integrate(), load() or save() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

  /** \brief Segment → instance decisions of the last successful integrate(). */
  const FrameAssociation& getLastAssociation () const { return association_; }

  // --------------------------------------------------------------------- instances
  /** \brief Number of object instances (the background not counted). */
  std::size_t numInstances () const { return instances_.size (); }

  /** \brief Ids of all instances, ascending. */
  std::vector<std::uint32_t> getInstanceIds () const;

  /** \brief The instance \a id, or null (with no error: test with hasInstance()). */
  ObjectInstance::ConstPtr getInstance (std::uint32_t id) const;

  /** \brief True when the map has instance \a id. */
  bool hasInstance (std::uint32_t id) const { return instances_.count (id) > 0; }

  /** \brief Adds an instance built elsewhere (e.g. read from a file).
   * \param[in] instance its id (not 0, not taken), volume (voxel size as
   * Parameters::instance) and bookkeeping
   * \return false, with the reason logged and in getLastError(), when the id is 0 or taken,
   * or the volume is missing or of another voxel size. */
  bool addInstance (const ObjectInstance::Ptr& instance);

  /** \brief Deletes an instance and its map. \return false when there is none. */
  bool removeInstance (std::uint32_t id);

  /** \brief The background (environment) map. */
  const SparseTSDFVolume& getBackground () const { return *background_; }

  /** \brief The background map as a shared pointer (for TSDFMesher, SurfaceRaycaster). */
  SparseTSDFVolume::ConstPtr getBackgroundVolume () const { return background_; }

  /** \brief Replaces the background map (e.g. by one read from a file).
   * \param[in] background a volume of the voxel size of Parameters::background
   * \return false, with the reason logged and in getLastError(), when it is null or of
   * another voxel size. */
  bool setBackground (const SparseTSDFVolume::Ptr& background);

  /** \brief The id the next new instance gets in PER_FRAME_SEGMENTS mode (ids are not reused
   * after removeInstance()). */
  std::uint32_t getNextInstanceId () const { return next_id_; }
  /** \brief Thinning cell of the instances' measured points, metres
   * (MultiTSDFMapParameters::measured_point_spacing, resolved). */
  float measuredPointSpacing () const;

  /** \brief Sets the next new instance id; it never goes below the largest id + 1. */
  void setNextInstanceId (std::uint32_t id);

  /** \brief Changes (to a value no map has had) whenever a map is created, removed or
   * replaced; caches of the set of maps (InstanceLabelRenderer) compare it. */
  std::uint64_t structureVersion () const { return structure_version_; }

  /** \brief Exchanges the contents of two maps: parameters, maps, instance bookkeeping, the
   * target and the last association (the pending input and the last error stay). */
  void swap (MultiTSDFMap& other);

  /** \brief Bytes held by all maps (SparseTSDFVolume::memoryUsage() summed). */
  std::size_t memoryUsage () const;

  // ---------------------------------------------------------------------- surfaces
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

  // ---------------------------------------------------------------- OccupancySource
  /** \brief The instance read as Target by the occupancy queries. \return false (and
   * PCL_ERROR) when there is no such instance; the previous target stays. */
  bool setTargetInstance (std::uint32_t id);
  /** \brief No target: every instance reads as OtherObject. */
  void clearTargetInstance () { target_id_ = 0; }
  /** \brief The instance read as Target; 0 for none. */
  std::uint32_t getTargetInstance () const { return target_id_; }

  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<OccupancyCell>& cells) const override;
  CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const override;
  Eigen::AlignedBox3f bounds () const override;
  /** \brief The target instance's observed surface inside \a region (map frame, metres):
   * the zero crossings of its signed distance (getInstanceSurface()) and its measured points
   * (ObjectInstance::measured_points). Evidence voxels are not used: a voxel's centre can lie
   * half a voxel diagonal from the point that marked it.
   * Appends nothing without a target. */
  void getTargetSurfacePoints (const Eigen::AlignedBox3f& region,
                               std::vector<Eigen::Vector3f>& points) const override;

  // ------------------------------------------------------------------- persistence
  /** \brief Writes \a directory/map.json (ids, classes, counts, parameters), background.tsdf
   * and instance_<id>.tsdf (saveMultiTSDFMap()).
   * \param[in] directory created if needed
   * \return false, with the reason logged and in getLastError(). */
  bool save (const std::string& directory) const;

  /** \brief Replaces the map by one written by save() (loadMultiTSDFMap()).
   * \param[in] directory the folder holding map.json
   * \return false, with the reason logged and in getLastError() (the map is unchanged),
   * when a file is missing, corrupt or inconsistent with map.json. */
  bool load (const std::string& directory);

private:
  bool fail (const char* where, const std::string& message) const;
  ObjectInstance::Ptr createInstance (std::uint32_t id);
  const Eigen::AlignedBox3f& instanceBounds (std::uint32_t id) const;
  void mapsChanged ();

  Parameters parameters_;
  SparseTSDFVolume::Ptr background_;
  std::map<std::uint32_t, ObjectInstance::Ptr> instances_;
  std::uint32_t next_id_ = 1;
  std::uint32_t target_id_ = 0;
  FrameAssociation association_;
  std::uint64_t structure_version_ = 0; // see structureVersion()

  // Input of the next integrate() (intrinsics and pose are filled there).
  ProjectiveFrame input_;
  std::string input_error_; // why the input cannot be integrated (unorganized), said by integrate()
  int labels_width_ = 0, labels_height_ = 0;
  bool has_input_ = false, has_labels_ = false;
  std::map<std::uint32_t, std::string> segment_classes_;
  CameraIntrinsics intrinsics_, estimated_intrinsics_;
  bool has_intrinsics_ = false, has_estimated_intrinsics_ = false;
  Eigen::Isometry3f pose_ = Eigen::Isometry3f::Identity ();
  mutable std::string last_error_; // const save() reports through it too

  // Renders the maps for per-frame association (created on first use).
  std::unique_ptr<InstanceLabelRenderer> label_renderer_;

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
