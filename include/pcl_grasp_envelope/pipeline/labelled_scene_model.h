#pragma once

#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>

#include <cstddef>

namespace pcl
{

/** \brief The scene model of frames whose labels are instance ids: a semantic MultiTSDFMap
 * (coarse background, one fine map per instance). Its objects are the map's instances, with
 * their ids; the occupancy source is the map itself with the target instance set; the mesh
 * colors each instance with MultiTSDFMap::instanceColor().
 *
 * The support plane is looked for (the largest plane of the background surface) only while
 * the up vector is unknown: the objects do not depend on it.
 */
class LabelledSceneModel : public SceneModel
{
public:
  using Ptr = std::shared_ptr<LabelledSceneModel>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const LabelledSceneModel>; ///< shared pointer to const

  /** \brief A model fusing into a MultiTSDFMap with \a parameters.
   * \param[in] parameters the map's settings (volumes, label mode, association)
   * \throws pcl::BadArgumentException for invalid parameters (as MultiTSDFMap does) */
  explicit LabelledSceneModel (const MultiTSDFMapParameters& parameters);

  bool isLabelled () const override { return true; }

  bool integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                  const Eigen::Isometry3f& camera_to_map) override;

  /** \brief The background (label 0) and every instance, as meshed by TSDFMesher.
   * \param[out] mesh replaced by the mesh */
  void getColoredMesh (pcl::PolygonMesh& mesh) const override;

  /** \brief The map's instances with at least getMinObjectPoints() surface points.
   * \param[out] found the instances as objects, and the support when the up vector is unknown
   * \return true: a map always yields its instances. */
  bool findObjects (SceneObjects& found) override;

  /** \brief The map, with \a target's instance as the target.
   * \param[in] target an instance of the map (its id is used)
   * \param[out] occupancy the map (shared: a later call retargets it)
   * \return false when the map has no instance with \a target's id. */
  bool getOccupancySource (const PipelineObject& target, OccupancySource::ConstPtr& occupancy) override;

  /** \brief The background's surface around \a object's foot (from 8 cm below its lowest
   * point to 2 cm above it, within 8 cm of its footprint): a plane within 15° of \a up with
   * at least 30 measured cells, which themselves lie on a plane within 15° of \a up (a steeper
   * surface is no support), its top no higher than 2 cm above the foot. */
  bool findSupportBelow (const PipelineObject& object, const Eigen::Vector3f& up,
                         Eigen::Vector4f& plane) const override;

  /** \brief Instances with fewer surface points are not objects (default 10: too little to fit). */
  void setMinObjectPoints (std::size_t points) { min_object_points_ = points; }
  /** \brief Fewest surface points of an object. */
  std::size_t getMinObjectPoints () const { return min_object_points_; }

  /** \brief The semantic map the frames are fused into. */
  const MultiTSDFMap& getMap () const { return *map_; }
  /** \brief The semantic map, shared (e.g. for a TSDFTracker). */
  MultiTSDFMap::ConstPtr getMapPointer () const { return map_; }

private:
  MultiTSDFMap::Ptr map_;
  std::size_t min_object_points_ = 10;
};

} // namespace pcl
