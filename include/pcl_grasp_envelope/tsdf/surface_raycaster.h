#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace pcl
{

/** \brief Renders TSDF surfaces for any camera by ray casting their marching-cubes meshes
 * in an Embree scene (RaycastScene).
 *
 * Each volume's surface is kept as one Embree geometry per TSDF block; update() re-meshes
 * the blocks changed since the last call and replaces only their geometries. Several
 * volumes can be added, each with a user id that comes back per pixel in the label image
 * (e.g. a background map and one map per object instance).
 */
class SurfaceRaycaster
{
public:
  using Ptr = std::shared_ptr<SurfaceRaycaster>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const SurfaceRaycaster>; ///< shared pointer to const

  /** \brief Empty raycaster on \a device (the process default when null). */
  explicit SurfaceRaycaster (grasp_envelope::embree::DevicePtr device = nullptr);
  ~SurfaceRaycaster ();

  /** \brief Renders only \a volume (user id 0); forgets volumes added before. */
  void setInputVolume (const SparseTSDFVolume::ConstPtr& volume);

  /** \brief The same for a volume held by the caller (not owned: it must outlive the
   * raycaster or the next setInputVolume() / clear()). */
  void setInputVolume (const SparseTSDFVolume& volume)
  {
    setInputVolume (SparseTSDFVolume::ConstPtr (&volume, [] (const SparseTSDFVolume*) {}));
  }

  /** \brief Adds a volume to render.
   * \param[in] volume the volume (shared: the raycaster re-meshes it on update())
   * \param[in] user_id what its pixels get in label images (ids need not be distinct, but 0
   * is what empty pixels get too)
   * \return its index (for getMesher()) */
  std::size_t addVolume (const SparseTSDFVolume::ConstPtr& volume, std::uint32_t user_id);

  /** \brief Removes all volumes. */
  void clear ();

  /** \brief Re-meshes and re-uploads what changed in the volumes since the last call, and
   * commits the scene. \return the number of block geometries replaced. */
  std::size_t update ();

  /** \brief Renders the surface seen by a camera (intrinsics, camera-to-map pose):
   * \a image is organized (width × height), the point of pixel (u, v) is the surface
   * point in the camera optical frame (so z is the depth, metres) with its unit normal in
   * the **camera** frame facing the camera (renderDepth() gives normals in the map frame);
   * NaN where no surface is within \a max_depth.
   * \a labels (if given) gets the user id per pixel (0 where nothing is hit).
   * Throws pcl::BadArgumentException for invalid intrinsics.
   * \param[in] intrinsics the camera
   * \param[in] camera_to_map the camera pose, map frame
   * \param[out] image organized surface points and normals, camera frame
   * \param[out] labels width × height user ids, or null
   * \param[in] max_depth farthest depth rendered, metres */
  void render (const CameraIntrinsics& intrinsics, const Eigen::Isometry3f& camera_to_map,
               pcl::PointCloud<pcl::PointNormal>& image, std::vector<std::uint32_t>* labels = nullptr,
               float max_depth = std::numeric_limits<float>::infinity ()) const;

  /** \brief Depth image only (metres, NaN for no hit), and normals in the **map** frame (3 per
   * pixel; render() gives camera-frame normals) when \a normals_map is given: the fast path of
   * render().
   * \param[in] intrinsics the camera
   * \param[in] camera_to_map the camera pose, map frame
   * \param[out] depth width × height depths along the optical axis, metres
   * \param[out] normals_map 3 × width × height normal components, or null
   * \param[out] labels width × height user ids, or null
   * \param[in] max_depth farthest depth rendered, metres */
  void renderDepth (const CameraIntrinsics& intrinsics, const Eigen::Isometry3f& camera_to_map,
                    std::vector<float>& depth, std::vector<float>* normals_map = nullptr,
                    std::vector<std::uint32_t>* labels = nullptr,
                    float max_depth = std::numeric_limits<float>::infinity ()) const;

  /** \brief The mesher of volume \a index (its meshes are current after update()). */
  const TSDFMesher& getMesher (std::size_t index = 0) const;

  /** \brief The Embree scene holding the block geometries. */
  const RaycastScene& getScene () const { return *scene_; }

  /** \brief Block geometries in the scene. */
  std::size_t numGeometries () const { return scene_->numMeshes (); }

private:
  struct Entry;
  grasp_envelope::embree::DevicePtr device_;
  std::unique_ptr<RaycastScene> scene_;
  std::vector<std::unique_ptr<Entry>> entries_;
};

namespace grasp_envelope
{
namespace reference
{

/** \brief Ray-marching reference renderer of a SparseTSDFVolume: along each pixel's ray, skips
 * unallocated blocks, steps by max(½ voxel, 0.8 · |distance|), at most 2 voxels, through
 * observed voxels and stops at the first + → − sign change of the trilinear distance, refined
 * to the zero crossing by bisection; the normal is the normalized trilinear gradient.
 * \param[in] volume the volume
 * \param[in] intrinsics the camera (valid, else pcl::BadArgumentException)
 * \param[in] camera_to_map the camera pose, map frame
 * \param[out] image as SurfaceRaycaster::render() (camera frame, NaN where nothing is hit)
 * \param[in] min_depth depth where marching starts, metres
 * \param[in] max_depth depth where it gives up, metres */
void raymarchTSDF (const SparseTSDFVolume& volume, const CameraIntrinsics& intrinsics,
                   const Eigen::Isometry3f& camera_to_map, pcl::PointCloud<pcl::PointNormal>& image,
                   float min_depth = 0.1f, float max_depth = 5.f);

} // namespace reference
} // namespace grasp_envelope

} // namespace pcl
