#include <pcl_grasp_envelope/simulation/simulated_camera_path.h>

#include <cmath>
#include <random>

namespace
{

constexpr float kPi = static_cast<float> (M_PI);
constexpr float kDegree = kPi / 180.f;

float
uniform (std::mt19937_64& rng, float lo, float hi)
{
  return std::uniform_real_distribution<float> (lo, hi) (rng);
}

// A camera at \a distance from \a look, \a yaw about z from the front (−y) and \a elevation
// above the horizontal, looking at \a look (radians, metres).
Eigen::Isometry3f
around (const Eigen::Vector3f& look, float yaw, float elevation, float distance)
{
  const Eigen::Vector3f dir (std::sin (yaw) * std::cos (elevation), -std::cos (yaw) * std::cos (elevation),
                             std::sin (elevation));
  return pcl::lookAtCameraPose (look + distance * dir, look);
}

} // namespace

Eigen::Isometry3f
pcl::lookAtCameraPose (const Eigen::Vector3f& eye, const Eigen::Vector3f& target)
{
  const Eigen::Vector3f z = (target - eye).normalized ();
  Eigen::Vector3f x = z.cross (Eigen::Vector3f::UnitZ ());
  if (x.norm () < 1e-6f) // looking straight up or down: any right vector
    x = Eigen::Vector3f::UnitX ();
  x.normalize ();
  const Eigen::Vector3f y = z.cross (x); // image down
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ().col (0) = x;
  pose.linear ().col (1) = y;
  pose.linear ().col (2) = z;
  pose.translation () = eye;
  return pose;
}

std::vector<Eigen::Isometry3f>
pcl::SimulatedRobotCameraPath::generate (const SimulatedScene& scene) const
{
  const SimulatedObject* target = scene.object (scene.target_id);
  const Eigen::Vector3f centre
    = target ? target->primitive.center : Eigen::Vector3f (0.f, 0.2f, scene.support_height + 0.1f);
  // Sec. IV-B: the gripper-mounted camera visits three predefined observation poses.
  std::vector<Eigen::Isometry3f> poses;
  poses.push_back (around (centre, -30.f * kDegree, 30.f * kDegree, 0.75f));
  poses.push_back (around (centre, 0.f, 40.f * kDegree, 0.70f));
  poses.push_back (around (centre, 30.f * kDegree, 30.f * kDegree, 0.75f));
  return poses;
}

std::vector<Eigen::Isometry3f>
pcl::SimulatedHandheldCameraPath::generate (const SimulatedScene& scene) const
{
  // An arc across the front, with slow wobble in height and distance and a few millimetres of
  // shake, looking at the middle of the support area.
  std::vector<Eigen::Isometry3f> poses;
  std::mt19937_64 rng (seed_ ^ 0x68616E6448656C64ULL);
  const float phase1 = uniform (rng, 0.f, 2.f * kPi), phase2 = uniform (rng, 0.f, 2.f * kPi);
  const Eigen::Vector3f look (0.5f * (scene.support_min.x () + scene.support_max.x ()),
                              0.5f * (scene.support_min.y () + scene.support_max.y ()) - 0.05f,
                              scene.support_height + 0.08f);
  std::normal_distribution<float> shake (0.f, 0.003f);
  for (int i = 0; i < num_frames_; ++i)
  {
    const float s = num_frames_ > 1 ? static_cast<float> (i) / (num_frames_ - 1) : 0.5f;
    const float yaw = (-40.f + 80.f * s) * kDegree;
    const float elevation = (32.f + 8.f * std::sin (2.f * kPi * s + phase1)) * kDegree;
    const float distance = 0.85f + 0.05f * std::sin (3.f * kPi * s + phase2);
    Eigen::Isometry3f pose = around (look, yaw, elevation, distance);
    pose.translation () += Eigen::Vector3f (shake (rng), shake (rng), shake (rng));
    poses.push_back (pose);
  }
  return poses;
}
