#pragma once

#include <pcl_grasp_envelope/simulation/simulated_scene.h>

#include <Eigen/Core>

#include <memory>
#include <random>
#include <string>

namespace pcl
{

/** \brief The furniture of a simulated scene and where its objects may stand: builds the
 * background (label 0) and the support area, and says how objects are spread on it.
 *
 * Map frame of every layout: z up, the floor at z = 0, the open side facing −y. create() gives
 * the layout of a SimulatedSceneKind; SimulatedObjectPlacement puts the objects on it.
 */
class SimulatedSceneLayout
{
public:
  using Ptr = std::shared_ptr<SimulatedSceneLayout>;            ///< shared pointer to a layout
  using ConstPtr = std::shared_ptr<const SimulatedSceneLayout>; ///< shared pointer to a const layout

  virtual ~SimulatedSceneLayout () = default;

  /** \brief The kind of scene this layout builds. */
  virtual SimulatedSceneKind getKind () const = 0;

  /** \brief Sets the background surfaces, the support height and the support area
   * (support_min, support_max) of \a scene; its objects are left alone. */
  virtual void build (SimulatedScene& scene) const = 0;

  /** \brief Least free space between the footprints of two objects that are not the target,
   * metres (how cluttered the scene is). */
  virtual float getObjectGap () const = 0;

  /** \brief Draws the target's position (x, y, map frame) from \a rng for a target of
   * footprint radius \a radius (metres) on the support of \a scene (after build()). */
  virtual Eigen::Vector2f drawTargetPosition (std::mt19937_64& rng, float radius,
                                              const SimulatedScene& scene) const = 0;

  /** \brief What the objects stand on, for messages ("shelf board", "table"). */
  virtual std::string getSupportName () const = 0;

  /** \brief The layout of \a kind. */
  static ConstPtr create (SimulatedSceneKind kind);
};

/** \brief A shelf unit: inner width 0.9 m, depth 0.4 m, 2 cm boards with tops at 0.10 … 1.50 m,
 * side walls and a back panel, on a floor. Objects stand on the board whose top is at 0.80 m,
 * 2 cm apart (moderate clutter); the target near the middle, 8–10 cm behind the front edge. */
class SimulatedShelfLayout : public SimulatedSceneLayout
{
public:
  SimulatedSceneKind getKind () const override { return SimulatedSceneKind::SHELF; }
  void build (SimulatedScene& scene) const override;
  float getObjectGap () const override { return 0.02f; }
  Eigen::Vector2f drawTargetPosition (std::mt19937_64& rng, float radius,
                                      const SimulatedScene& scene) const override;
  std::string getSupportName () const override { return "shelf board"; }
};

/** \brief A table: a 1.2 × 0.8 m top at 0.72 m on four legs, on a floor. Objects stand 8 cm
 * apart; the target within 3 cm of the middle of the top. */
class SimulatedTableLayout : public SimulatedSceneLayout
{
public:
  SimulatedSceneKind getKind () const override { return SimulatedSceneKind::TABLE; }
  void build (SimulatedScene& scene) const override;
  float getObjectGap () const override { return 0.08f; }
  Eigen::Vector2f drawTargetPosition (std::mt19937_64& rng, float radius,
                                      const SimulatedScene& scene) const override;
  std::string getSupportName () const override { return "table"; }
};

} // namespace pcl
