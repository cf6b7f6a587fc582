#pragma once

#include <pcl_grasp_envelope/simulation/simulated_scene.h>
#include <pcl_grasp_envelope/simulation/simulated_scene_layout.h>

#include <cstdint>
#include <string>

namespace pcl
{

/** \brief Puts the objects of a simulated scene on the support of its layout, at random from
 * a seed: the target first, then the other kinds shuffled (cycling when more objects are asked
 * for than there are kinds), each resting on the support at a random yaw.
 *
 * Random sequential placement: an object goes where its footprint circle keeps the layout's
 * gap to every other object, 6 cm to the target (so the fingers fit), stays on the support
 * and does not stand between the target and the open side (−y). When the objects jam, the
 * placement starts over from a seed derived from the seed (30 times) before it fails.
 * Deterministic: the same seed and settings give the same objects.
 */
class SimulatedObjectPlacement
{
public:
  /** \brief Least free space between the target's footprint and any other, metres. */
  static constexpr float kTargetGap = 0.06f;

  /** \brief Seed of the kinds' order, their dimensions, positions, yaws and colors (default 1). */
  void setSeed (std::uint64_t seed) { seed_ = seed; }
  /** \brief The seed (see setSeed()). */
  std::uint64_t getSeed () const { return seed_; }

  /** \brief Number of objects including the target (≥ 1; default 5). */
  void setNumObjects (int n) { num_objects_ = n; }
  /** \brief The number of objects (see setNumObjects()). */
  int getNumObjects () const { return num_objects_; }

  /** \brief Kind of the target, always object 1 (default: bottle). */
  void setTargetKind (SimulatedObjectKind kind) { target_kind_ = kind; }
  /** \brief The target's kind (see setTargetKind()). */
  SimulatedObjectKind getTargetKind () const { return target_kind_; }

  /** \brief Replaces the objects of \a scene, whose background \a layout has built, by newly
   * placed ones and makes object 1 the target.
   * \param[in] layout the layout that built the scene's background (gaps, target position)
   * \param[in,out] scene a scene whose support is set; its objects and target id are replaced
   * \return false, logged and in getLastError(), when the objects do not fit on the support
   * (the scene's objects are then incomplete) */
  bool place (const SimulatedSceneLayout& layout, SimulatedScene& scene);

  /** \brief Why the last place() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  std::uint64_t seed_ = 1;
  int num_objects_ = 5;
  SimulatedObjectKind target_kind_ = SimulatedObjectKind::BOTTLE;
  std::string last_error_;
};

} // namespace pcl
