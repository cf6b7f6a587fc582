#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/raycast/embree_device.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

namespace pcl
{

/** \brief Triangle meshes in an Embree 3 scene with batch ray queries (cast many rays, get
 * arrays back). Robust (watertight) traversal; meshes can be added and removed between
 * commits; queries are const and thread-safe after commit().
 */
class RaycastScene
{
public:
  using Ptr = std::shared_ptr<RaycastScene>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const RaycastScene>; ///< shared pointer to const

  /** \brief A ray: origin and direction (need not be unit; t is in units of its length),
   * searched over [t_near, t_far]. */
  struct Ray
  {
    Eigen::Vector3f origin = Eigen::Vector3f::Zero ();     ///< map frame, metres
    Eigen::Vector3f direction = Eigen::Vector3f::UnitZ (); ///< map frame; its length is the unit of t
    float t_near = 0.f;                                    ///< start of the searched interval
    float t_far = std::numeric_limits<float>::infinity (); ///< end of the searched interval
  };

  /** \brief Where a ray first met a surface. */
  struct Hit
  {
    float t = std::numeric_limits<float>::infinity ();    ///< ray parameter; infinity: no hit
    std::uint32_t geometry_id = RTC_INVALID_GEOMETRY_ID;  ///< id returned by addMesh()
    std::uint32_t primitive_id = RTC_INVALID_GEOMETRY_ID; ///< triangle index within the mesh
    std::uint32_t user_id = 0;                            ///< the user id given to addMesh()
    Eigen::Vector3f normal = Eigen::Vector3f::Zero ();    ///< unit geometric normal, facing the ray
    /** \brief True when the ray met a surface. */
    bool hit () const { return t < std::numeric_limits<float>::infinity (); }
  };

  /** \brief Empty scene on \a device (the process default when null). */
  explicit RaycastScene (grasp_envelope::embree::DevicePtr device = nullptr);
  ~RaycastScene ();
  RaycastScene (const RaycastScene&) = delete;
  RaycastScene& operator= (const RaycastScene&) = delete;

  /** \brief Adds a triangle mesh; invalid indices throw pcl::BadArgumentException. Call
   * commit() before queries.
   * \param[in] vertices map frame, metres
   * \param[in] triangles three indices into \a vertices each
   * \param[in] user_id comes back in hits (e.g. an instance label)
   * \return the geometry id */
  std::uint32_t addMesh (const std::vector<Eigen::Vector3f>& vertices,
                         const std::vector<Eigen::Vector3i>& triangles, std::uint32_t user_id = 0);

  /** \brief Removes a mesh added before; unknown ids are ignored. */
  void removeMesh (std::uint32_t geometry_id);

  /** \brief Builds the acceleration structure for the meshes added or removed since. */
  void commit ();

  /** \brief Number of meshes in the scene. */
  std::size_t numMeshes () const { return num_meshes_; }

  /** \brief First hit of each ray; \a hits is resized to rays.size(). OpenMP-parallel. */
  void castRays (const std::vector<Ray>& rays, std::vector<Hit>& hits) const;

  /** \brief One ray per pixel of a camera (intrinsics, camera-to-map pose): hits in row-major
   * order (index v·width + u), t being the depth along the optical axis (z) in metres.
   * Traced as 16-ray packets over 4 × 4 pixel tiles (rtcIntersect16), OpenMP over tiles;
   * the hits equal castRays() on the same rays.
   * \param[in] intrinsics the camera (valid, else pcl::BadArgumentException)
   * \param[in] camera_to_map the camera pose, map frame
   * \param[out] hits width × height hits
   * \param[in] max_depth farthest depth searched, metres */
  void castCamera (const CameraIntrinsics& intrinsics, const Eigen::Isometry3f& camera_to_map,
                   std::vector<Hit>& hits, float max_depth = std::numeric_limits<float>::infinity ()) const;

  /** \brief Like castCamera() but only into flat images (row-major, NaN / 0 where nothing
   * is hit), skipping the Hit array: \a depth (metres along the optical axis), and when
   * not null \a normals_map (unit geometric normal in the map frame facing the camera, 3
   * floats per pixel) and \a user_ids (the user id of the mesh hit, 0 for none).
   * \param[in] intrinsics the camera (valid, else pcl::BadArgumentException)
   * \param[in] camera_to_map the camera pose, map frame
   * \param[out] depth width × height depths, metres
   * \param[out] normals_map 3 × width × height normal components, or null
   * \param[out] user_ids width × height user ids, or null
   * \param[in] max_depth farthest depth searched, metres */
  void castCameraImages (const CameraIntrinsics& intrinsics, const Eigen::Isometry3f& camera_to_map,
                         std::vector<float>& depth, std::vector<float>* normals_map = nullptr,
                         std::vector<std::uint32_t>* user_ids = nullptr,
                         float max_depth = std::numeric_limits<float>::infinity ()) const;

  /** \brief For scenes that change often (meshes replaced between commits): a dynamic
   * scene with a faster, lower-quality build. Call before adding meshes. */
  void setDynamic (bool dynamic);

private:
  grasp_envelope::embree::DevicePtr device_;
  grasp_envelope::embree::ScenePtr scene_;
  std::vector<std::uint32_t> user_ids_; // by geometry id
  std::size_t num_meshes_ = 0;
  bool committed_ = false;
};

} // namespace pcl
