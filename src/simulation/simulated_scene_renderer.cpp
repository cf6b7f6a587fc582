#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_renderer.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

pcl::SimulatedSceneRenderer::SimulatedSceneRenderer () = default;

pcl::SimulatedSceneRenderer::~SimulatedSceneRenderer () = default;

void
pcl::SimulatedSceneRenderer::setInputScene (const SimulatedScene& scene)
{
  raycast_.reset (new RaycastScene);
  colors_.clear ();
  auto add
    = [this] (const IndexedTriangleMesh& mesh, std::uint32_t label, const std::array<std::uint8_t, 3>& color)
  {
    const std::uint32_t id = raycast_->addMesh (mesh.vertices, mesh.triangles, label);
    if (colors_.size () <= id)
      colors_.resize (id + 1);
    colors_[id] = color;
  };
  for (const auto& b : scene.background)
    add (b.mesh, 0, b.color);
  for (const auto& o : scene.objects)
    add (o.mesh, o.id, o.color);
  raycast_->commit ();
  intrinsics_ = scene.intrinsics;
  noise_ = scene.noise;
  noise_model_ = scene.noise_model;
  seed_ = scene.seed;
}

pcl::DepthNoiseModel
pcl::SimulatedSceneRenderer::getEffectiveNoiseModel () const
{
  DepthNoiseModel model = noise_model_;
  if (!noise_)
  {
    // Noise off: the clean depth, only the sensor's range limits remain.
    model.axial_noise = model.quantize = false;
    model.edge_dropout = model.random_dropout = 0.f;
    model.max_incidence_angle = static_cast<float> (M_PI);
  }
  return model;
}

bool
pcl::SimulatedSceneRenderer::render (const Eigen::Isometry3f& camera_to_map, std::size_t frame_index,
                                     pcl::PointCloud<pcl::PointXYZRGBL>& cloud)
{
  const char* where = "pcl::SimulatedSceneRenderer::render";
  last_error_.clear ();
  std::string why;
  if (!raycast_)
    return grasp_envelope::reportError (where, "no scene is set (setInputScene)", &last_error_);
  if (!intrinsics_.isValid (&why))
    return grasp_envelope::reportError (where, "invalid intrinsics: " + why, &last_error_);
  if (!isRigidTransform (camera_to_map, 1e-3f, &why))
    return grasp_envelope::reportError (where, "the camera pose is not rigid: " + why, &last_error_);

  // Clean depth, label and incidence angle per pixel.
  const CameraIntrinsics& k = intrinsics_;
  std::vector<RaycastScene::Hit> hits;
  raycast_->castCamera (k, camera_to_map, hits);
  const std::size_t n = hits.size ();
  std::vector<float> depth (n, std::numeric_limits<float>::quiet_NaN ()), incidence (n, 0.f);
  const Eigen::Matrix3f rot = camera_to_map.linear ();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t> (v) * k.width + u;
      if (!hits[i].hit ())
        continue;
      depth[i] = hits[i].t;
      const Eigen::Vector3f ray
        = (rot * Eigen::Vector3f ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f)).normalized ();
      incidence[i] = std::acos (std::min (1.f, std::abs (ray.dot (hits[i].normal))));
    }

  // The sensor: noise stream (seed, frame index).
  std::seed_seq seq{static_cast<std::uint32_t> (seed_), static_cast<std::uint32_t> (seed_ >> 32),
                    static_cast<std::uint32_t> (frame_index), 0x6e6f6973u};
  std::mt19937_64 rng (seq);
  std::vector<float> noisy;
  getEffectiveNoiseModel ().apply (k, depth, incidence, rng, noisy);

  cloud.width = static_cast<std::uint32_t> (k.width);
  cloud.height = static_cast<std::uint32_t> (k.height);
  cloud.resize (n);
  cloud.width = static_cast<std::uint32_t> (k.width);
  cloud.height = static_cast<std::uint32_t> (k.height);
  cloud.is_dense = false;
  cloud.sensor_origin_ = Eigen::Vector4f::Zero ();
  cloud.sensor_orientation_ = Eigen::Quaternionf::Identity ();
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t> (v) * k.width + u;
      pcl::PointXYZRGBL& p = cloud[i];
      p.label = 0;
      p.r = p.g = p.b = 0;
      p.a = 255;
      if (!std::isfinite (noisy[i]))
      {
        p.x = p.y = p.z = nan;
        continue;
      }
      const Eigen::Vector3f q = k.backProject (static_cast<float> (u), static_cast<float> (v), noisy[i]);
      p.x = q.x ();
      p.y = q.y ();
      p.z = q.z ();
      p.label = hits[i].user_id;
      const auto& c = colors_[hits[i].geometry_id];
      p.r = c[0];
      p.g = c[1];
      p.b = c[2];
    }
  return true;
}
