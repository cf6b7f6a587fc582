#pragma once

#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>

namespace pcl
{

/** \brief The scene model of frames without instance labels: one SparseTSDFVolume. Its
 * objects are found on the volume's surface by UnlabelledInstanceSegmentation: the support
 * plane (and everything below it) is removed and the rest is split into Euclidean clusters,
 * numbered 1, 2, … by decreasing size. The occupancy source is the volume with the target
 * cluster's surface marked as target (TargetMarkingOccupancySource); the mesh is one grey
 * surface, label 0 (clusters are not colored).
 */
class UnlabelledSceneModel : public SceneModel
{
public:
  using Ptr = std::shared_ptr<UnlabelledSceneModel>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const UnlabelledSceneModel>; ///< shared pointer to const
  /** \brief The segmentation run on the surface points. */
  using Segmentation = UnlabelledInstanceSegmentation<pcl::PointXYZ>;

  /** \brief A model fusing into one SparseTSDFVolume with \a parameters. The segmentation
   * starts from settings scaled to the voxel size v: plane inlier distance 1.5 v, cluster
   * tolerance 2 v, clusters of at least 30 points, points below the support removed.
   * \param[in] parameters the volume's settings
   * \throws pcl::BadArgumentException for invalid parameters (as SparseTSDFVolume does) */
  explicit UnlabelledSceneModel (const SparseTSDFVolumeParameters& parameters);

  bool isLabelled () const override { return false; }

  bool integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                  const Eigen::Isometry3f& camera_to_map) override;

  /** \brief The volume's surface as meshed by TSDFMesher, grey, label 0.
   * \param[out] mesh replaced by the mesh */
  void getColoredMesh (pcl::PolygonMesh& mesh) const override;

  /** \brief Segments the volume's surface points (getSegmentation(), with the up vector).
   * \param[out] found the clusters as objects, the support plane if one was removed
   * \return false when nothing fused has a surface or the segmentation fails. */
  bool findObjects (SceneObjects& found) override;

  /** \brief The volume, with the cells holding \a target's surface points as target.
   * \param[in] target an object of the last findObjects()
   * \param[out] occupancy a TargetMarkingOccupancySource over the volume
   * \return false when \a target has no surface points. */
  bool getOccupancySource (const PipelineObject& target, OccupancySource::ConstPtr& occupancy) override;

  /** \brief The segmentation's settings, to change before findObjects(); findObjects() sets its
   * input cloud and its up vector (from setUpVector(), default angle tolerance). */
  Segmentation& getSegmentation () { return segmentation_; }

  /** \brief The volume the frames are fused into. */
  const SparseTSDFVolume& getVolume () const { return *volume_; }

private:
  SparseTSDFVolume::Ptr volume_;
  Segmentation segmentation_;
};

} // namespace pcl
