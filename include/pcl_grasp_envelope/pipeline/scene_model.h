#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief An object of a fused scene: an instance of the semantic map (labelled frames) or a
 * segment above the support (unlabelled frames, UnlabelledInstanceSegmentation). */
struct PipelineObject
{
  std::uint32_t id = 0;                                ///< instance id / cluster number (≥ 1)
  pcl::PointCloud<pcl::PointXYZ>::Ptr surface;         ///< surface points, map frame
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero (); ///< mean of the surface points, map frame
  Eigen::AlignedBox3f bounds;                          ///< bounding box of the surface points, map frame
};

/** \brief What SceneModel::findObjects() found. */
struct SceneObjects
{
  /** \brief The objects, in the order of their ids (ascending). */
  std::vector<PipelineObject> objects;
  /** \brief True when a support plane was found (see support_normal). */
  bool has_support = false;
  /** \brief Unit normal of the support plane (the largest plane), map frame, oriented to its
   * free side: along the up vector when one is set, else towards the map origin (the camera
   * of a static map). Zero when has_support is false. */
  Eigen::Vector3f support_normal = Eigen::Vector3f::Zero ();
  /** \brief The support plane [a, b, c, d] (a·x + b·y + c·z + d = 0, (a, b, c) =
   * support_normal), map frame; zero when has_support is false or the model finds only the
   * normal. */
  Eigen::Vector4f support_plane = Eigen::Vector4f::Zero ();
  /** \brief Why objects is empty, in words for a user (empty when there are objects). */
  std::string reason;
};

/** \brief The scene a GraspEnvelopePipeline run builds from its frames: it fuses frames, finds
 * the objects, meshes the surface and hands the estimation its occupancy with a chosen target.
 *
 * Two implementations: LabelledSceneModel (a semantic MultiTSDFMap; objects are its instances)
 * for frames whose labels are instance ids, and UnlabelledSceneModel (one SparseTSDFVolume;
 * objects by support-plane removal and locally convex segmentation) for all others.
 *
 * \code
 * pcl::SceneModel::Ptr model = std::make_shared<pcl::UnlabelledSceneModel> (volume_parameters);
 * model->setUpVector (Eigen::Vector3f::UnitZ ());
 * for (const auto& frame : frames)
 *   model->integrate (frame.cloud, frame.intrinsics, frame.camera_to_map);
 * pcl::SceneObjects found;
 * pcl::OccupancySource::ConstPtr occupancy;
 * if (model->findObjects (found) && !found.objects.empty ()
 *     && model->getOccupancySource (found.objects.front (), occupancy))
 *   estimation.setOccupancySource (occupancy);
 * \endcode
 */
class SceneModel
{
public:
  using Ptr = std::shared_ptr<SceneModel>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const SceneModel>; ///< shared pointer to const
  /** \brief The frames' cloud: organized, camera optical frame, label = instance id (or 0). */
  using Cloud = pcl::PointCloud<pcl::PointXYZRGBL>;

  virtual ~SceneModel () = default;

  SceneModel (const SceneModel&) = delete;
  SceneModel& operator= (const SceneModel&) = delete;

  /** \brief True when the objects are the instances of labelled frames (ids are the frames'
   * instance labels), false when they are clusters numbered 1, 2, … by decreasing size. */
  virtual bool isLabelled () const = 0;

  /** \brief Up direction of the map frame (any length), used to find the support plane; zero
   * (the default) when it is not known, e.g. a static camera without poses: then planes of any
   * orientation qualify and their normals face the map origin. */
  void setUpVector (const Eigen::Vector3f& up) { up_ = up; }
  /** \brief Up direction of the map frame, as set (zero: unknown). */
  const Eigen::Vector3f& getUpVector () const { return up_; }

  /** \brief Fuses one frame into the model.
   * \param[in] cloud organized cloud, camera optical frame, metres (NaN: no measurement)
   * \param[in] intrinsics intrinsics of \a cloud
   * \param[in] camera_to_map pose of the camera in the map frame (rigid)
   * \return false when the frame cannot be fused (no valid depth in range, bad intrinsics, a
   * non-rigid pose; the map logs which); the model is unchanged and later frames still fuse. */
  virtual bool integrate (const Cloud::ConstPtr& cloud, const CameraIntrinsics& intrinsics,
                          const Eigen::Isometry3f& camera_to_map)
    = 0;

  /** \brief The fused surface as one mesh, map frame: vertices pcl::PointXYZRGBL with "label"
   * the object id where the model knows it (0 for the background) and "rgb" its color.
   * \param[out] mesh replaced by the mesh (empty when nothing is fused) */
  virtual void getColoredMesh (pcl::PolygonMesh& mesh) const = 0;

  /** \brief Finds the objects of the fused map (and the support plane, see SceneObjects).
   * \param[out] found the objects, the support, and why there are no objects if so
   * \return false with getLastError() when the map cannot be segmented (e.g. nothing fused
   * has a surface). Finding no object is not a failure: found.reason says why. */
  virtual bool findObjects (SceneObjects& found) = 0;

  /** \brief The scene's occupancy for GraspEnvelopeEstimation, with \a target as the object
   * to grasp (CellLabel::TARGET).
   * \param[in] target an object of the last findObjects()
   * \param[out] occupancy the source; it shares the model's map, so it reflects later fusion
   * and, for the labelled model, a later call's target
   * \return false with getLastError() when \a target is not an object of this model. */
  virtual bool getOccupancySource (const PipelineObject& target, OccupancySource::ConstPtr& occupancy) = 0;

  /** \brief The support surface right under \a object, when the model can tell it: a plane
   * whose normal lies within 15° of \a up, fitted to the background surface around the
   * object's foot. The default knows none.
   * \param[in] object an object of the last findObjects()
   * \param[in] up the map's up direction (any length but zero)
   * \param[out] plane [a, b, c, d] with (a, b, c) the unit normal along \a up
   * \return true when a plane was found */
  virtual bool findSupportBelow (const PipelineObject& object, const Eigen::Vector3f& up,
                                 Eigen::Vector4f& plane) const
  {
    (void)object;
    (void)up;
    (void)plane;
    return false;
  }

  /** \brief Why the last findObjects() or getOccupancySource() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

protected:
  SceneModel () = default;

  /** \brief Reports \a message from \a where (reportError), keeps it for getLastError() and
   * returns false. */
  bool fail (const char* where, const std::string& message);

  Eigen::Vector3f up_ = Eigen::Vector3f::Zero (); ///< up direction of the map frame (zero: unknown)
  std::string last_error_;                        ///< why the last operation failed
};

} // namespace pcl
