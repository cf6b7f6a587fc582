#include <pcl_grasp_envelope/raycast/raycast_scene.h>

#include <pcl/exceptions.h>

#include <cmath>

pcl::RaycastScene::RaycastScene (grasp_envelope::embree::DevicePtr device) :
  device_ (device ? std::move (device) : grasp_envelope::embree::defaultDevice ())
{
  scene_.reset (rtcNewScene (device_.get ()));
  if (!scene_)
    throw pcl::PCLException ("RaycastScene: rtcNewScene failed: "
                               + grasp_envelope::embree::lastError (device_.get ()),
                             __FILE__, __func__, __LINE__);
  // Robust traversal: rays through shared edges and vertices are not lost (watertight meshes).
  rtcSetSceneFlags (scene_.get (), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality (scene_.get (), RTC_BUILD_QUALITY_HIGH);
}

pcl::RaycastScene::~RaycastScene () = default;

std::uint32_t
pcl::RaycastScene::addMesh (const std::vector<Eigen::Vector3f>& vertices,
                            const std::vector<Eigen::Vector3i>& triangles, std::uint32_t user_id)
{
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || static_cast<std::size_t> (t[k]) >= vertices.size ())
        throw pcl::BadArgumentException ("RaycastScene::addMesh: triangle index " + std::to_string (t[k])
                                           + " out of range (" + std::to_string (vertices.size ())
                                           + " vertices)",
                                         __FILE__, __func__, __LINE__);
  grasp_envelope::embree::GeometryPtr geom (rtcNewGeometry (device_.get (), RTC_GEOMETRY_TYPE_TRIANGLE));
  if (!geom)
    throw pcl::PCLException ("RaycastScene: rtcNewGeometry failed: "
                               + grasp_envelope::embree::lastError (device_.get ()),
                             __FILE__, __func__, __LINE__);
  // Embree copies nothing: buffers it allocates are owned by the geometry.
  auto* vb = static_cast<float*> (rtcSetNewGeometryBuffer (
    geom.get (), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof (float), vertices.size ()));
  auto* ib = static_cast<unsigned*> (rtcSetNewGeometryBuffer (
    geom.get (), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof (unsigned), triangles.size ()));
  if ((!vb && !vertices.empty ()) || (!ib && !triangles.empty ()))
    throw pcl::PCLException ("RaycastScene: out of memory for a mesh of " + std::to_string (triangles.size ())
                               + " triangles",
                             __FILE__, __func__, __LINE__);
  for (std::size_t i = 0; i < vertices.size (); ++i)
    for (int k = 0; k < 3; ++k)
      vb[3 * i + k] = vertices[i][k];
  for (std::size_t i = 0; i < triangles.size (); ++i)
    for (int k = 0; k < 3; ++k)
      ib[3 * i + k] = static_cast<unsigned> (triangles[i][k]);
  rtcCommitGeometry (geom.get ());
  const std::uint32_t id = rtcAttachGeometry (scene_.get (), geom.get ());
  if (user_ids_.size () <= id)
    user_ids_.resize (id + 1, 0);
  user_ids_[id] = user_id;
  ++num_meshes_;
  committed_ = false;
  return id; // the scene holds its own reference to the geometry
}

void
pcl::RaycastScene::removeMesh (std::uint32_t geometry_id)
{
  if (geometry_id >= user_ids_.size () || !rtcGetGeometry (scene_.get (), geometry_id))
    return;
  rtcDetachGeometry (scene_.get (), geometry_id);
  --num_meshes_;
  committed_ = false;
}

void
pcl::RaycastScene::commit ()
{
  rtcCommitScene (scene_.get ());
  committed_ = true;
}

void
pcl::RaycastScene::castRays (const std::vector<RaycastScene::Ray>& rays,
                             std::vector<RaycastScene::Hit>& hits) const
{
  if (!committed_)
    throw pcl::PCLException ("RaycastScene: commit() the scene before casting rays", __FILE__, __func__,
                             __LINE__);
  hits.assign (rays.size (), RaycastScene::Hit ());
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t> (rays.size ());
#pragma omp parallel
  {
    grasp_envelope::embree::ScopedDenormalsOff denormals_off;
    RTCIntersectContext context;
    rtcInitIntersectContext (&context);
#pragma omp for schedule(dynamic, 1024)
    for (std::ptrdiff_t i = 0; i < n; ++i)
    {
      const RaycastScene::Ray& r = rays[i];
      RTCRayHit rh;
      grasp_envelope::embree::initRayHit (rh, r.origin.data (), r.direction.data (), r.t_near, r.t_far);
      rtcIntersect1 (scene_.get (), &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        continue;
      RaycastScene::Hit& h = hits[i];
      h.t = rh.ray.tfar;
      h.geometry_id = rh.hit.geomID;
      h.primitive_id = rh.hit.primID;
      h.user_id = user_ids_[rh.hit.geomID];
      Eigen::Vector3f n (rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
      n.normalize ();
      if (n.dot (r.direction) > 0.f)
        n = -n;
      h.normal = n;
    }
  }
}

namespace
{

// Traces one ray per pixel as 16-ray packets over 4 × 4 tiles (coherent rays share BVH
// nodes, which is where packets win) and hands each hit pixel to `store`.
template <typename Store>
void
traceCameraTiles (RTCScene scene, const pcl::CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                  float max_depth, Store&& store)
{
  const Eigen::Matrix3f r = camera_to_map.linear ();
  const Eigen::Vector3f o = camera_to_map.translation ();
  const int tiles_u = (k.width + 3) / 4, tiles_v = (k.height + 3) / 4;
  const int num_tiles = tiles_u * tiles_v;
#pragma omp parallel
  {
    pcl::grasp_envelope::embree::ScopedDenormalsOff denormals_off;
    RTCIntersectContext context;
    rtcInitIntersectContext (&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas (64) RTCRayHit16 packet;
    alignas (64) int valid[16];
#pragma omp for schedule(dynamic, 16)
    for (int tile = 0; tile < num_tiles; ++tile)
    {
      const int u0 = (tile % tiles_u) * 4, v0 = (tile / tiles_u) * 4;
      for (int l = 0; l < 16; ++l)
      {
        const int u = u0 + (l & 3), v = v0 + (l >> 2);
        valid[l] = (u < k.width && v < k.height) ? -1 : 0;
        // Direction with unit z in the camera frame, so t is the depth along the optical axis.
        const Eigen::Vector3f d = r * Eigen::Vector3f ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
        packet.ray.org_x[l] = o.x ();
        packet.ray.org_y[l] = o.y ();
        packet.ray.org_z[l] = o.z ();
        packet.ray.dir_x[l] = d.x ();
        packet.ray.dir_y[l] = d.y ();
        packet.ray.dir_z[l] = d.z ();
        packet.ray.tnear[l] = 0.f;
        packet.ray.tfar[l] = max_depth;
        packet.ray.time[l] = 0.f;
        packet.ray.mask[l] = 0xFFFFFFFFu; // Debian's Embree has ray masks: 0 hits nothing
        packet.ray.id[l] = static_cast<unsigned> (l);
        packet.ray.flags[l] = 0;
        packet.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.primID[l] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16 (valid, scene, &context, &packet);
      for (int l = 0; l < 16; ++l)
      {
        if (!valid[l] || packet.hit.geomID[l] == RTC_INVALID_GEOMETRY_ID)
          continue;
        const int u = u0 + (l & 3), v = v0 + (l >> 2);
        Eigen::Vector3f n (packet.hit.Ng_x[l], packet.hit.Ng_y[l], packet.hit.Ng_z[l]);
        n.normalize ();
        const Eigen::Vector3f d (packet.ray.dir_x[l], packet.ray.dir_y[l], packet.ray.dir_z[l]);
        if (n.dot (d) > 0.f)
          n = -n;
        store (static_cast<std::size_t> (v) * k.width + u, packet.ray.tfar[l], packet.hit.geomID[l],
               packet.hit.primID[l], n);
      }
    }
  }
}

} // namespace

void
pcl::RaycastScene::setDynamic (bool dynamic)
{
  rtcSetSceneFlags (scene_.get (),
                    dynamic ? (RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_DYNAMIC) : RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality (scene_.get (), dynamic ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_HIGH);
  committed_ = false;
}

void
pcl::RaycastScene::castCamera (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                               std::vector<RaycastScene::Hit>& hits, float max_depth) const
{
  std::string error;
  if (!k.isValid (&error))
    throw pcl::BadArgumentException ("RaycastScene::castCamera: " + error, __FILE__, __func__, __LINE__);
  if (!committed_)
    throw pcl::PCLException ("RaycastScene: commit() the scene before casting rays", __FILE__, __func__,
                             __LINE__);
  hits.assign (static_cast<std::size_t> (k.width) * k.height, RaycastScene::Hit ());
  traceCameraTiles (scene_.get (), k, camera_to_map, max_depth,
                    [&] (std::size_t pix, float t, unsigned geom, unsigned prim, const Eigen::Vector3f& n)
                    {
                      RaycastScene::Hit& h = hits[pix];
                      h.t = t;
                      h.geometry_id = geom;
                      h.primitive_id = prim;
                      h.user_id = user_ids_[geom];
                      h.normal = n;
                    });
}

void
pcl::RaycastScene::castCameraImages (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                                     std::vector<float>& depth, std::vector<float>* normals,
                                     std::vector<std::uint32_t>* user_ids, float max_depth) const
{
  std::string error;
  if (!k.isValid (&error))
    throw pcl::BadArgumentException ("RaycastScene::castCameraImages: " + error, __FILE__, __func__,
                                     __LINE__);
  if (!committed_)
    throw pcl::PCLException ("RaycastScene: commit() the scene before casting rays", __FILE__, __func__,
                             __LINE__);
  const std::size_t n = static_cast<std::size_t> (k.width) * k.height;
  depth.assign (n, std::numeric_limits<float>::quiet_NaN ());
  if (normals)
    normals->assign (3 * n, std::numeric_limits<float>::quiet_NaN ());
  if (user_ids)
    user_ids->assign (n, 0u);
  traceCameraTiles (scene_.get (), k, camera_to_map, max_depth,
                    [&] (std::size_t pix, float t, unsigned geom, unsigned, const Eigen::Vector3f& nm)
                    {
                      depth[pix] = t;
                      if (normals)
                        for (int c = 0; c < 3; ++c)
                          (*normals)[3 * pix + c] = nm[c];
                      if (user_ids)
                        (*user_ids)[pix] = user_ids_[geom];
                    });
}
