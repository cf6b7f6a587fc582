#pragma once

#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <vector>

namespace pcl
{

/** \brief The scene model of frames without instance labels: one SparseTSDFVolume, whose
 * objects UnlabelledInstanceSegmentation finds (support plane removed, the rest split into
 * locally convex segments, numbered 1, 2, … by decreasing size).
 *
 * What is segmented: when a single frame was fused, that organized frame itself (at the
 * sensor's resolution, with organized plane segmentation; getFrameSegmentation()); after
 * several frames, the fused surface of the volume (getSegmentation()). Points that match an
 * empty-scene frame (addBackgroundFrame()) never belong to an object.
 *
 * The occupancy source is the volume with the target's points marked as target
 * (TargetMarkingOccupancySource). The mesh is colored by instance once findObjects() has run:
 * vertices near an object's points get its id and pcl::instanceColor(), the rest label 0.
 */
class UnlabelledSceneModel : public SceneModel
{
public:
  using Ptr = std::shared_ptr<UnlabelledSceneModel>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const UnlabelledSceneModel>; ///< shared pointer to const
  /** \brief The segmentation run on the fused surface points. */
  using Segmentation = UnlabelledInstanceSegmentation<pcl::PointXYZ>;
  /** \brief The segmentation run on a single organized frame (camera frame). */
  using FrameSegmentation = UnlabelledInstanceSegmentation<pcl::PointXYZRGBL>;

  /** \brief A model fusing into one SparseTSDFVolume with \a parameters. The surface
   * segmentation starts from settings scaled to the voxel size v: plane inlier distance 1.5 v,
   * supervoxels of v (seeds 4 v), segments of at least 30 points, points below the support
   * removed; the frame segmentation from its defaults with segments of at least 300 pixels.
   * \param[in] parameters the volume's settings
   * \throws pcl::BadArgumentException for invalid parameters (as SparseTSDFVolume does) */
  explicit UnlabelledSceneModel (const SparseTSDFVolumeParameters& parameters);

  bool isLabelled () const override { return false; }

  bool integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                  const Eigen::Isometry3f& camera_to_map) override;

  /** \brief Adds an empty-scene frame (same camera, nothing on the support): points within the
   * background tolerance of a point it measured are background.
   * \param[in] cloud organized cloud, camera optical frame, metres (NaN: no measurement)
   * \param[in] intrinsics intrinsics of \a cloud
   * \param[in] camera_to_map pose of its camera in the map frame (rigid)
   * \return false when \a cloud is not organized, the intrinsics do not fit it or the pose is
   * not rigid (getLastError()). */
  bool addBackgroundFrame (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                           const Eigen::Isometry3f& camera_to_map);
  /** \brief Largest depth difference from an empty-scene frame that still counts as background,
   * metres (default 0.01: twice a Kinect-class sensor's noise at 1 m; 2 cm would take the lower
   * half of a 2 cm thick object lying on the support for background). */
  void setBackgroundTolerance (float metres) { background_tolerance_ = metres; }
  /** \brief Number of empty-scene frames added. */
  std::size_t numBackgroundFrames () const { return backgrounds_.size (); }

  /** \brief The volume's surface as meshed by TSDFMesher: grey (label 0) before findObjects(),
   * then colored by the objects found.
   * \param[out] mesh replaced by the mesh */
  void getColoredMesh (pcl::PolygonMesh& mesh) const override;

  /** \brief Segments the single fused frame, or the volume's surface points (with the up
   * vector), and drops background points.
   * \param[out] found the segments as objects, map frame; the support plane if one was removed
   * \return false when nothing fused has a surface or the segmentation fails. */
  bool findObjects (SceneObjects& found) override;

  /** \brief The volume, with the cells holding \a target's surface points as target.
   * \param[in] target an object of the last findObjects()
   * \param[out] occupancy a TargetMarkingOccupancySource over the volume
   * \return false when \a target has no surface points. */
  bool getOccupancySource (const PipelineObject& target, OccupancySource::ConstPtr& occupancy) override;

  /** \brief The surface segmentation's settings, to change before findObjects(); findObjects()
   * sets its input cloud, its up vector (from setUpVector(), default angle tolerance) and its
   * background indices. */
  Segmentation& getSegmentation () { return segmentation_; }
  /** \brief The single-frame segmentation's settings (camera frame; findObjects() sets its input,
   * its up vector in the camera frame and its background indices). */
  FrameSegmentation& getFrameSegmentation () { return frame_segmentation_; }
  /** \brief Segment a single fused frame itself (default true) rather than the fused surface. */
  void setSegmentSingleFrame (bool enable) { segment_single_frame_ = enable; }

  /** \brief The volume the frames are fused into. */
  const SparseTSDFVolume& getVolume () const { return *volume_; }
  /** \brief The volume, shared (e.g. for a TSDFTracker). */
  SparseTSDFVolume::ConstPtr getVolumePointer () const { return volume_; }

private:
  struct View
  {
    Cloud::ConstPtr cloud;
    Eigen::Isometry3f camera_to_map;
    CameraIntrinsics intrinsics;
  };

  /** True when \a p (map frame) lies on an empty-scene frame's surface. */
  bool isBackground (const Eigen::Vector3f& p) const;
  bool segmentFrame (SceneObjects& found);
  bool segmentSurface (SceneObjects& found);

  SparseTSDFVolume::Ptr volume_;
  Segmentation segmentation_;
  FrameSegmentation frame_segmentation_;
  bool segment_single_frame_ = true;
  std::size_t fused_frames_ = 0;
  View first_frame_;              ///< the first fused frame (kept while it is the only one)
  std::vector<View> backgrounds_; ///< empty-scene frames
  mutable std::shared_ptr<pcl::KdTreeFLANN<pcl::PointXYZ>> background_tree_; ///< their points, map frame
  float background_tolerance_ = 0.01f;                                       ///< metres
  pcl::PointCloud<pcl::PointXYZL> labelled_points_; ///< the objects' points, label = id (for the mesh)
};

} // namespace pcl
