#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>

#include <pcl/exceptions.h>

#include <tsl/robin_map.h>

#include <cmath>
#include <limits>

struct pcl::SurfaceRaycaster::Entry
{
  SparseTSDFVolume::ConstPtr volume;
  TSDFMesher mesher;
  std::uint32_t user_id = 0;
  std::uint64_t synced_generation = 0;
  // Block key → Embree geometry id of its mesh.
  tsl::robin_map<std::uint64_t, std::uint32_t, grasp_envelope::CellKeyHash> geometries;
};

pcl::SurfaceRaycaster::SurfaceRaycaster (grasp_envelope::embree::DevicePtr device) :
  device_ (device ? std::move (device) : grasp_envelope::embree::defaultDevice ())
{
  clear ();
}

pcl::SurfaceRaycaster::~SurfaceRaycaster () = default;

void
pcl::SurfaceRaycaster::clear ()
{
  entries_.clear ();
  scene_.reset (new RaycastScene (device_));
  // Block meshes are replaced between frames: a dynamic scene rebuilds faster.
  scene_->setDynamic (true);
  scene_->commit ();
}

void
pcl::SurfaceRaycaster::setInputVolume (const SparseTSDFVolume::ConstPtr& volume)
{
  clear ();
  addVolume (volume, 0);
}

std::size_t
pcl::SurfaceRaycaster::addVolume (const SparseTSDFVolume::ConstPtr& volume, std::uint32_t user_id)
{
  if (!volume)
    throw pcl::BadArgumentException ("SurfaceRaycaster::addVolume: null volume", __FILE__, __func__,
                                     __LINE__);
  std::unique_ptr<Entry> e (new Entry);
  e->volume = volume;
  e->mesher.setInputVolume (volume);
  e->user_id = user_id;
  entries_.push_back (std::move (e));
  return entries_.size () - 1;
}

const pcl::TSDFMesher&
pcl::SurfaceRaycaster::getMesher (std::size_t index) const
{
  if (index >= entries_.size ())
    throw pcl::BadArgumentException ("SurfaceRaycaster::getMesher: no volume " + std::to_string (index),
                                     __FILE__, __func__, __LINE__);
  return entries_[index]->mesher;
}

std::size_t
pcl::SurfaceRaycaster::update ()
{
  std::size_t replaced = 0;
  for (auto& ep : entries_)
  {
    Entry& e = *ep;
    e.mesher.update ();
    for (const Eigen::Vector3i& b : e.mesher.removedBlocks ())
    {
      auto it = e.geometries.find (grasp_envelope::packCellKey (b));
      if (it != e.geometries.end ())
      {
        scene_->removeMesh (it->second);
        e.geometries.erase (it);
        ++replaced;
      }
    }
    if (e.mesher.generation () == e.synced_generation)
      continue;
    const std::uint64_t synced = e.synced_generation;
    e.mesher.forEachBlockMesh (
      [&] (const TSDFBlockMesh& m)
      {
        if (m.generation <= synced)
          return;
        const std::uint64_t key = grasp_envelope::packCellKey (m.block_index);
        auto it = e.geometries.find (key);
        if (it != e.geometries.end ())
        {
          scene_->removeMesh (it->second);
          e.geometries.erase (it);
        }
        if (!m.triangles.empty ())
          e.geometries.emplace (key, scene_->addMesh (m.vertices, m.triangles, e.user_id));
        ++replaced;
      });
    e.synced_generation = e.mesher.generation ();
  }
  scene_->commit ();
  return replaced;
}

void
pcl::SurfaceRaycaster::renderDepth (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                                    std::vector<float>& depth, std::vector<float>* normals_map,
                                    std::vector<std::uint32_t>* labels, float max_depth) const
{
  scene_->castCameraImages (k, camera_to_map, depth, normals_map, labels, max_depth);
}

void
pcl::SurfaceRaycaster::render (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                               pcl::PointCloud<pcl::PointNormal>& image, std::vector<std::uint32_t>* labels,
                               float max_depth) const
{
  std::vector<float> depth, normals;
  scene_->castCameraImages (k, camera_to_map, depth, &normals, labels, max_depth);
  image.resize (static_cast<std::size_t> (k.width) * k.height);
  image.width = static_cast<std::uint32_t> (k.width);
  image.height = static_cast<std::uint32_t> (k.height);
  image.is_dense = false;
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t> (v) * k.width + u;
      pcl::PointNormal& p = image[i];
      const float z = depth[i];
      if (!std::isfinite (z))
      {
        p.x = p.y = p.z = p.normal_x = p.normal_y = p.normal_z = nan;
        p.curvature = 0.f;
        continue;
      }
      p.getVector3fMap () = Eigen::Vector3f ((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      p.getNormalVector3fMap ()
        = r_cw * Eigen::Vector3f (normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
      p.curvature = 0.f;
    }
}

void
pcl::grasp_envelope::reference::raymarchTSDF (const SparseTSDFVolume& volume, const CameraIntrinsics& k,
                                              const Eigen::Isometry3f& camera_to_map,
                                              pcl::PointCloud<pcl::PointNormal>& image, float min_depth,
                                              float max_depth)
{
  std::string error;
  if (!k.isValid (&error))
    throw pcl::BadArgumentException ("raymarchTSDF: " + error, __FILE__, __func__, __LINE__);
  image.resize (static_cast<std::size_t> (k.width) * k.height);
  image.width = static_cast<std::uint32_t> (k.width);
  image.height = static_cast<std::uint32_t> (k.height);
  image.is_dense = false;
  const float vs = volume.getVoxelSize ();
  const float bs = vs * TSDFBlock::kSide;
  const Eigen::Matrix3f r = camera_to_map.linear ();
  const Eigen::Matrix3f r_cw = r.transpose ();
  const Eigen::Vector3f o = camera_to_map.translation ();
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  const int n = k.width * k.height;
#pragma omp parallel for schedule(dynamic, 64)
  for (int i = 0; i < n; ++i)
  {
    const int u = i % k.width, v = i / k.width;
    pcl::PointNormal& out = image[i];
    out.x = out.y = out.z = out.normal_x = out.normal_y = out.normal_z = nan;
    out.curvature = 0.f;
    const Eigen::Vector3f ray_cam ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
    const Eigen::Vector3f d = r * ray_cam; // t is the depth along the optical axis
    const float len = d.norm ();
    float t = min_depth, t_prev = 0.f, s_prev = 0.f;
    bool prev_valid = false;
    while (t < max_depth)
    {
      const Eigen::Vector3f p = o + t * d;
      const Eigen::Vector3i b ((p / bs).array ().floor ().cast<int> ());
      if (!volume.findBlock (b))
      {
        // Skip to where the ray leaves this block.
        float t_exit = std::numeric_limits<float>::infinity ();
        for (int a = 0; a < 3; ++a)
          if (d[a] != 0.f)
          {
            const float bound = (d[a] > 0.f ? (b[a] + 1) : b[a]) * bs;
            t_exit = std::min (t_exit, (bound - o[a]) / d[a]);
          }
        t = std::max (t_exit, t) + 1e-4f / len;
        prev_valid = false;
        continue;
      }
      float s;
      if (!volume.getDistance (p, s))
      {
        prev_valid = false;
        t += 0.5f * vs / len;
        continue;
      }
      if (prev_valid && s_prev > 0.f && s <= 0.f)
      {
        // Zero crossing in [t_prev, t]: bisection on the trilinear distance.
        float lo = t_prev, hi = t, s_lo = s_prev, s_hi = s;
        for (int it = 0; it < 12; ++it)
        {
          const float mid = 0.5f * (lo + hi);
          float sm;
          if (!volume.getDistance (o + mid * d, sm))
            break;
          if (sm > 0.f)
          {
            lo = mid;
            s_lo = sm;
          }
          else
          {
            hi = mid;
            s_hi = sm;
          }
        }
        const float t_hit = (s_lo - s_hi) != 0.f ? lo + (hi - lo) * s_lo / (s_lo - s_hi) : 0.5f * (lo + hi);
        const Eigen::Vector3f hit = o + t_hit * d;
        float sh;
        Eigen::Vector3f g;
        out.getVector3fMap () = ray_cam * t_hit;
        if (volume.getDistanceAndGradient (hit, sh, g) && g.squaredNorm () > 0.f)
        {
          Eigen::Vector3f nc = r_cw * g.normalized ();
          out.getNormalVector3fMap () = nc;
        }
        break;
      }
      prev_valid = true;
      t_prev = t;
      s_prev = s;
      // At most two voxels a step, so a wall two voxels thick is never stepped over.
      t += std::min (2.f * vs, std::max (0.5f * vs, 0.8f * std::abs (s))) / len;
    }
  }
}
