#pragma once

#include <pcl_grasp_envelope/simulation/simulated_scene.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <vector>

namespace pcl
{

/** \brief A look-at camera pose: optical frame (z forward, x right, y down) at \a eye looking at
 * \a target with the map's +z as up (any right vector when looking straight up or down). */
Eigen::Isometry3f lookAtCameraPose (const Eigen::Vector3f& eye, const Eigen::Vector3f& target);

/** \brief Where the camera of a simulated scene looks from: the camera-to-map poses of the
 * frames, in order, for a layout. Every pose is a lookAtCameraPose() from the front (−y). */
class SimulatedCameraPath
{
public:
  using Ptr = std::shared_ptr<SimulatedCameraPath>;            ///< shared pointer to a path
  using ConstPtr = std::shared_ptr<const SimulatedCameraPath>; ///< shared pointer to a const path

  virtual ~SimulatedCameraPath () = default;

  /** \brief The camera-to-map poses (camera optical frame → map frame) of the frames of
   * \a scene (its layout and target). */
  virtual std::vector<Eigen::Isometry3f> generate (const SimulatedScene& scene) const = 0;
};

/** \brief The three predefined observation poses of a gripper-mounted camera (Sec. IV-B),
 * looking at the target's primitive centre (or above the middle of the support when there is
 * no target): 30° to the left at 30° elevation from 0.75 m, straight ahead at 40° from 0.70 m,
 * 30° to the right at 30° from 0.75 m. */
class SimulatedRobotCameraPath : public SimulatedCameraPath
{
public:
  std::vector<Eigen::Isometry3f> generate (const SimulatedScene& scene) const override;
};

/** \brief A hand-held camera: an arc across the front from −40° to +40° about the middle of
 * the support, at 32° ± 8° elevation and 0.85 ± 0.05 m distance wobbling slowly (random
 * phases), with a few millimetres (σ = 3 mm) of shake per frame. Deterministic for a seed. */
class SimulatedHandheldCameraPath : public SimulatedCameraPath
{
public:
  /** \brief Seed of the wobble phases and the shake (default 1). */
  void setSeed (std::uint64_t seed) { seed_ = seed; }
  /** \brief The seed (see setSeed()). */
  std::uint64_t getSeed () const { return seed_; }

  /** \brief Number of frames along the arc (default 30). */
  void setNumFrames (int n) { num_frames_ = n; }
  /** \brief The number of frames (see setNumFrames()). */
  int getNumFrames () const { return num_frames_; }

  std::vector<Eigen::Isometry3f> generate (const SimulatedScene& scene) const override;

private:
  std::uint64_t seed_ = 1;
  int num_frames_ = 30;
};

} // namespace pcl
