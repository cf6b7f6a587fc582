#pragma once

#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>
#include <pcl_grasp_envelope/simulation/simulated_scene.h>

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

namespace pcl
{

/** \brief One simulated object in its own frame, as a SimulatedObjectModel generates it:
 * origin at the primitive centre, z up (the object's axis), metres. */
struct SimulatedObjectShape
{
  IndexedTriangleMesh mesh;     ///< closed triangle mesh, object frame
  SimulatedPrimitive primitive; ///< the primitive it should get, object frame (centre at the origin)
};

/** \brief The model of one SimulatedObjectKind: draws the dimensions of an instance from a
 * random generator and builds its mesh and primitive, and knows the colors the kind comes in.
 *
 * Models draw from the generator in a fixed order, so a scene is the same for the same seed.
 * create() gives the model of a kind; the concrete models say what each kind looks like.
 */
class SimulatedObjectModel
{
public:
  using Ptr = std::shared_ptr<SimulatedObjectModel>;            ///< shared pointer to a model
  using ConstPtr = std::shared_ptr<const SimulatedObjectModel>; ///< shared pointer to a const model

  /** \brief A color, RGB 0–255. */
  using Color = std::array<std::uint8_t, 3>;

  virtual ~SimulatedObjectModel () = default;

  /** \brief The kind this model builds. */
  virtual SimulatedObjectKind getKind () const = 0;

  /** \brief A new instance: its random dimensions drawn from \a rng, its mesh and primitive
   * in the object frame. */
  virtual SimulatedObjectShape generate (std::mt19937_64& rng) const = 0;

  /** \brief The colors instances of this kind come in (not empty). */
  virtual const std::vector<Color>& getColors () const = 0;

  /** \brief One of getColors(), drawn uniformly from \a rng. */
  Color drawColor (std::mt19937_64& rng) const;

  /** \brief The model of \a kind. */
  static ConstPtr create (SimulatedObjectKind kind);
};

/** \brief A bottle: a lathed body of radius 30–36 mm and height 20–25 cm with shoulder, neck and
 * cap; its primitive is the body cylinder. */
class SimulatedBottleModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::BOTTLE; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

/** \brief A mug: a thin-walled hollow cylinder (radius 38–45 mm, height 85–105 mm, 5 mm wall,
 * 8 mm bottom) with a half-torus handle; its primitive is the body cylinder without the handle. */
class SimulatedMugModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::MUG; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

/** \brief A cardboard box of 10–16 × 6–8.5 × 10–20 cm; its primitive is the bounding cylinder
 * about the vertical axis. */
class SimulatedBoxModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::BOX; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

/** \brief A ball of radius 35–50 mm; its primitive is the sphere itself. */
class SimulatedBallModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::BALL; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

/** \brief A sitting teddy of ellipsoids (body, head, ears, snout, arms, legs; scaled by
 * 0.9–1.15, facing −y); its primitive is the bounding sphere about the bounding box centre. */
class SimulatedPlushToyModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::PLUSH_TOY; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

/** \brief A standing pig of ellipsoids (body along y, head with snout and ears at the front,
 * four legs, a tail; about 8 × 15 × 11.6 cm, scaled by 0.85–1.05, facing −y); its primitive is
 * the bounding sphere about the bounding box centre. */
class SimulatedPigToyModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::PIG_TOY; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

/** \brief A stack of 2–4 Duplo 2 × 4 bricks (63.8 × 31.8 × 19.2 mm, each turned by 0° or 90°
 * and shifted by a stud pitch) with the studs of the top brick; its primitive is the bounding
 * cylinder about the vertical axis. */
class SimulatedBrickStackModel : public SimulatedObjectModel
{
public:
  SimulatedObjectKind getKind () const override { return SimulatedObjectKind::BRICK_STACK; }
  SimulatedObjectShape generate (std::mt19937_64& rng) const override;
  const std::vector<Color>& getColors () const override;
};

} // namespace pcl
