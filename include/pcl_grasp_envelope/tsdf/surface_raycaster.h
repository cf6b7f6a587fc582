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

/** \brief Renders TSDF surfaces for any camera: the first hit of each pixel's ray with the
 * volumes' marching-cubes meshes (depth, normal, label).
 *
 * update() re-meshes the blocks changed since the last call (one mesh per TSDF block). Two
 * methods give the same first hits:
 * - Method::ZBUFFER (default): the block meshes are drawn into a depth buffer. Each triangle
 *   is tested against the pixel rays in ray space (edge functions of the camera-frame vertices,
 *   so a pixel on an edge shared by two triangles is never lost), the depth is the exact
 *   ray–plane distance; blocks outside the view or behind the depth drawn so far are skipped.
 *   No acceleration structure: update() costs only the re-meshing.
 * - Method::EMBREE: one Embree geometry per block in a RaycastScene (update() replaces only
 *   the changed blocks' geometries), traced as ray packets.
 *
 * Several volumes can be added, each with a user id that comes back per pixel in the label
 * image (e.g. a background map and one map per object instance).
 */
class SurfaceRaycaster
{
public:
  using Ptr = std::shared_ptr<SurfaceRaycaster>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const SurfaceRaycaster>; ///< shared pointer to const

  /** \brief How render() and renderDepth() find the first hits (see the class description). */
  enum class Method
  {
    ZBUFFER, ///< block meshes drawn into a depth buffer with exact ray-space tests
    EMBREE   ///< Embree ray packets against one geometry per block
  };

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

  /** \brief Chooses the method (default Method::ZBUFFER). Call update() after a change: it
   * prepares all blocks for the new method (Method::EMBREE renders nothing before). */
  void setMethod (Method method);

  /** \brief The method set by setMethod(). */
  Method getMethod () const { return method_; }

  /** \brief Threads of Method::ZBUFFER renders (0, the default: OpenMP's default count). The
   * images are the same for any count. */
  void setNumberOfThreads (unsigned int threads) { num_threads_ = threads; }

  /** \brief Re-meshes what changed in the volumes since the last call and prepares it for
   * rendering (Method::EMBREE: replaces those blocks' geometries and commits the scene).
   * \return the number of block meshes replaced, added or removed. */
  std::size_t update ();

  /** \brief Renders the surface seen by a camera (intrinsics, camera-to-map pose):
   * \a image is organized (width × height), the point of pixel (u, v) is the surface
   * point in the camera optical frame (so z is the depth, metres) with its unit normal in
   * the **camera** frame facing the camera (renderDepth() gives normals in the map frame);
   * NaN where no surface is within \a max_depth.
   * \a labels (if given) gets the user id per pixel (0 where nothing is hit). Depths are
   * searched over (0, max_depth]. OpenMP-parallel (Method::ZBUFFER: over bands of image rows).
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

  /** \brief The Embree scene holding the block geometries (empty unless the method is
   * Method::EMBREE). */
  const RaycastScene& getScene () const { return *scene_; }

  /** \brief Block meshes with triangles that are rendered (after the last update()). */
  std::size_t numGeometries () const { return num_blocks_; }

  /** \brief Triangles rendered (after the last update()). */
  std::size_t numTriangles () const;

private:
  struct Entry;
  struct DrawList;
  void resetScene ();
  grasp_envelope::embree::DevicePtr device_;
  std::unique_ptr<RaycastScene> scene_;
  std::vector<std::unique_ptr<Entry>> entries_;
  std::unique_ptr<DrawList> draw_;
  Method method_ = Method::ZBUFFER;
  bool method_changed_ = false;
  std::size_t num_blocks_ = 0;
  unsigned int num_threads_ = 0;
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
