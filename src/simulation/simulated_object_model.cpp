#include <pcl_grasp_envelope/simulation/simulated_object_model.h>

#include <algorithm>
#include <cmath>

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

float
uniform (std::mt19937_64& rng, float lo, float hi)
{
  return std::uniform_real_distribution<float> (lo, hi) (rng);
}

Eigen::Affine3f
at (float x, float y, float z)
{
  return Eigen::Affine3f (Eigen::Translation3f (x, y, z));
}

// Moves a model built with its base at z = 0 so the origin is at (0, 0, centre_z).
void
recentre (pcl::SimulatedObjectShape& m, const Eigen::Vector3f& centre)
{
  m.mesh.transform (Eigen::Affine3f (Eigen::Translation3f (-centre)));
}

// Moves the origin of a model of parts to its bounding box centre and makes its primitive the
// sphere about it that holds every vertex.
void
centreInBoundingSphere (pcl::SimulatedObjectShape& m)
{
  const auto b = m.mesh.bounds ();
  recentre (m, 0.5f * (b.first + b.second));
  float radius = 0.f;
  for (const auto& v : m.mesh.vertices)
    radius = std::max (radius, v.norm ());
  m.primitive.type = pcl::PrimitiveShape::SPHERE;
  m.primitive.radius = radius;
}

} // namespace

pcl::SimulatedObjectModel::Color
pcl::SimulatedObjectModel::drawColor (std::mt19937_64& rng) const
{
  const std::vector<Color>& palette = getColors ();
  return palette[std::uniform_int_distribution<std::size_t> (0, palette.size () - 1) (rng)];
}

pcl::SimulatedObjectModel::ConstPtr
pcl::SimulatedObjectModel::create (SimulatedObjectKind kind)
{
  switch (kind)
  {
  case SimulatedObjectKind::BOTTLE:
    return std::make_shared<SimulatedBottleModel> ();
  case SimulatedObjectKind::MUG:
    return std::make_shared<SimulatedMugModel> ();
  case SimulatedObjectKind::BOX:
    return std::make_shared<SimulatedBoxModel> ();
  case SimulatedObjectKind::BALL:
    return std::make_shared<SimulatedBallModel> ();
  case SimulatedObjectKind::PLUSH_TOY:
    return std::make_shared<SimulatedPlushToyModel> ();
  case SimulatedObjectKind::BRICK_STACK:
    return std::make_shared<SimulatedBrickStackModel> ();
  case SimulatedObjectKind::PIG_TOY:
    return std::make_shared<SimulatedPigToyModel> ();
  }
  return std::make_shared<SimulatedBoxModel> ();
}

// ----------------------------------------------------------------------------- bottle

pcl::SimulatedObjectShape
pcl::SimulatedBottleModel::generate (std::mt19937_64& rng) const
{
  const float r = uniform (rng, 0.030f, 0.036f), h = uniform (rng, 0.20f, 0.25f);
  const float neck = 0.012f, cap = 0.0135f;
  SimulatedObjectShape m;
  m.mesh = grasp_envelope::mesh_primitives::lathe ({{0.f, 0.f},
                                                    {r, 0.f},
                                                    {r, 0.62f * h},
                                                    {0.75f * r, 0.72f * h},
                                                    {neck, 0.80f * h},
                                                    {neck, 0.93f * h},
                                                    {cap, 0.93f * h},
                                                    {cap, h},
                                                    {0.f, h}},
                                                   48);
  recentre (m, {0.f, 0.f, 0.5f * h});
  m.primitive.type = PrimitiveShape::CYLINDER;
  m.primitive.radius = r;
  m.primitive.height = h;
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedBottleModel::getColors () const
{
  static const std::vector<Color> colors{{{40, 120, 200}}, {{60, 170, 90}}, {{220, 220, 230}}};
  return colors;
}

// -------------------------------------------------------------------------------- mug

pcl::SimulatedObjectShape
pcl::SimulatedMugModel::generate (std::mt19937_64& rng) const
{
  const float r = uniform (rng, 0.038f, 0.045f), h = uniform (rng, 0.085f, 0.105f);
  const float wall = 0.005f, bottom = 0.008f;
  SimulatedObjectShape m;
  // Thin-walled hollow cylinder: outer wall, rim, inner wall, inner floor (Sec. IV: the cup's
  // inner and outer walls are both visible).
  m.mesh = grasp_envelope::mesh_primitives::lathe (
    {{0.f, 0.f}, {r, 0.f}, {r, h}, {r - wall, h}, {r - wall, bottom}, {0.f, bottom}}, 64);
  // Handle: half a torus in the x-z plane, its ends sunk into the wall.
  const float major = 0.3f * h, minor = 0.0065f;
  IndexedTriangleMesh handle
    = grasp_envelope::mesh_primitives::torus (major, minor, -0.5f * kPi, 0.5f * kPi, 24, 12);
  Eigen::Affine3f t
    = at (r - minor, 0.f, 0.5f * h) * Eigen::AngleAxisf (0.5f * kPi, Eigen::Vector3f::UnitX ());
  m.mesh.append (handle, t);
  recentre (m, {0.f, 0.f, 0.5f * h});
  m.primitive.type = PrimitiveShape::CYLINDER;
  m.primitive.radius = r;
  m.primitive.height = h;
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedMugModel::getColors () const
{
  static const std::vector<Color> colors{{{200, 40, 40}}, {{240, 240, 235}}, {{40, 60, 140}}};
  return colors;
}

// -------------------------------------------------------------------------------- box

pcl::SimulatedObjectShape
pcl::SimulatedBoxModel::generate (std::mt19937_64& rng) const
{
  const Eigen::Vector3f size (uniform (rng, 0.10f, 0.16f), uniform (rng, 0.06f, 0.085f),
                              uniform (rng, 0.10f, 0.20f));
  SimulatedObjectShape m;
  m.mesh = grasp_envelope::mesh_primitives::box (size);
  m.primitive.type = PrimitiveShape::CYLINDER;
  m.primitive.radius = 0.5f * std::hypot (size.x (), size.y ());
  m.primitive.height = size.z ();
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedBoxModel::getColors () const
{
  static const std::vector<Color> colors{{{190, 150, 100}}, {{170, 130, 80}}};
  return colors;
}

// ------------------------------------------------------------------------------- ball

pcl::SimulatedObjectShape
pcl::SimulatedBallModel::generate (std::mt19937_64& rng) const
{
  const float r = uniform (rng, 0.035f, 0.05f);
  SimulatedObjectShape m;
  m.mesh = grasp_envelope::mesh_primitives::sphere (r, 40, 20);
  m.primitive.type = PrimitiveShape::SPHERE;
  m.primitive.radius = r;
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedBallModel::getColors () const
{
  static const std::vector<Color> colors{{{240, 200, 30}}, {{230, 90, 30}}, {{60, 180, 220}}};
  return colors;
}

// -------------------------------------------------------------------------- plush toy

pcl::SimulatedObjectShape
pcl::SimulatedPlushToyModel::generate (std::mt19937_64& rng) const
{
  const float s = uniform (rng, 0.9f, 1.15f);
  SimulatedObjectShape m;
  auto part = [&] (const Eigen::Vector3f& radii, const Eigen::Vector3f& centre)
  {
    m.mesh.append (grasp_envelope::mesh_primitives::ellipsoid (s * radii, 28, 14),
                   Eigen::Affine3f (Eigen::Translation3f (s * centre)));
  };
  // A sitting teddy, facing −y in its frame, base at z = 0.
  part ({0.042f, 0.036f, 0.050f}, {0.f, 0.f, 0.050f});    // body
  part ({0.034f, 0.034f, 0.034f}, {0.f, 0.f, 0.125f});    // head
  part ({0.012f, 0.008f, 0.012f}, {0.024f, 0.f, 0.155f}); // ears
  part ({0.012f, 0.008f, 0.012f}, {-0.024f, 0.f, 0.155f});
  part ({0.014f, 0.012f, 0.011f}, {0.f, -0.031f, 0.118f});    // snout
  part ({0.014f, 0.014f, 0.032f}, {0.046f, -0.005f, 0.065f}); // arms
  part ({0.014f, 0.014f, 0.032f}, {-0.046f, -0.005f, 0.065f});
  part ({0.017f, 0.028f, 0.016f}, {0.022f, -0.024f, 0.016f}); // legs
  part ({0.017f, 0.028f, 0.016f}, {-0.022f, -0.024f, 0.016f});
  centreInBoundingSphere (m);
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedPlushToyModel::getColors () const
{
  static const std::vector<Color> colors{{{150, 100, 60}}, {{210, 180, 140}}};
  return colors;
}

// ---------------------------------------------------------------------------- pig toy

pcl::SimulatedObjectShape
pcl::SimulatedPigToyModel::generate (std::mt19937_64& rng) const
{
  const float s = uniform (rng, 0.85f, 1.05f);
  SimulatedObjectShape m;
  auto part = [&] (const Eigen::Vector3f& radii, const Eigen::Vector3f& centre)
  {
    m.mesh.append (grasp_envelope::mesh_primitives::ellipsoid (s * radii, 28, 14),
                   Eigen::Affine3f (Eigen::Translation3f (s * centre)));
  };
  // A standing pig, facing −y in its frame, base at z = 0.
  part ({0.040f, 0.050f, 0.036f}, {0.f, 0.f, 0.056f});        // body, along y
  part ({0.032f, 0.030f, 0.031f}, {0.f, -0.052f, 0.074f});    // head
  part ({0.015f, 0.010f, 0.012f}, {0.f, -0.083f, 0.068f});    // snout
  part ({0.011f, 0.006f, 0.013f}, {0.019f, -0.050f, 0.103f}); // ears
  part ({0.011f, 0.006f, 0.013f}, {-0.019f, -0.050f, 0.103f});
  for (const float x : {0.022f, -0.022f})
    for (const float y : {0.030f, -0.030f})
      part ({0.012f, 0.012f, 0.017f}, {x, y, 0.017f});    // legs
  part ({0.007f, 0.007f, 0.007f}, {0.f, 0.052f, 0.064f}); // tail
  centreInBoundingSphere (m);
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedPigToyModel::getColors () const
{
  static const std::vector<Color> colors{{{240, 160, 170}}, {{250, 190, 200}}};
  return colors;
}

// ------------------------------------------------------------------------ brick stack

pcl::SimulatedObjectShape
pcl::SimulatedBrickStackModel::generate (std::mt19937_64& rng) const
{
  // Duplo 2 × 4 bricks (63.8 × 31.8 × 19.2 mm, studs Ø 9.4 mm × 4.5 mm).
  const Eigen::Vector3f brick (0.0638f, 0.0318f, 0.0192f);
  const int n = std::uniform_int_distribution<int> (2, 4) (rng);
  SimulatedObjectShape m;
  float z = 0.f;
  Eigen::Affine3f top = Eigen::Affine3f::Identity ();
  for (int i = 0; i < n; ++i)
  {
    // Each brick rotated by 0° or 90° and shifted by a stud pitch, like a child's stack.
    const bool turn = std::uniform_int_distribution<int> (0, 1) (rng) == 1;
    const float shift = 0.016f * static_cast<float> (std::uniform_int_distribution<int> (-1, 1) (rng));
    top = at (turn ? 0.f : shift, turn ? shift : 0.f, z + 0.5f * brick.z ())
          * Eigen::AngleAxisf (turn ? 0.5f * kPi : 0.f, Eigen::Vector3f::UnitZ ());
    m.mesh.append (grasp_envelope::mesh_primitives::box (brick), top);
    z += brick.z ();
  }
  for (int sx = 0; sx < 4; ++sx)
    for (int sy = 0; sy < 2; ++sy)
      m.mesh.append (grasp_envelope::mesh_primitives::cylinder (0.0047f, 0.0045f, 16),
                     top * at (-0.024f + 0.016f * sx, -0.008f + 0.016f * sy, 0.5f * brick.z ()));
  const auto b = m.mesh.bounds ();
  const Eigen::Vector3f centre (0.5f * (b.first.x () + b.second.x ()), 0.5f * (b.first.y () + b.second.y ()),
                                0.5f * (b.first.z () + b.second.z ()));
  recentre (m, centre);
  float radius = 0.f;
  for (const auto& v : m.mesh.vertices)
    radius = std::max (radius, v.head<2> ().norm ());
  m.primitive.type = PrimitiveShape::CYLINDER;
  m.primitive.radius = radius;
  m.primitive.height = b.second.z () - b.first.z ();
  return m;
}

const std::vector<pcl::SimulatedObjectModel::Color>&
pcl::SimulatedBrickStackModel::getColors () const
{
  static const std::vector<Color> colors{{{210, 30, 30}}, {{250, 200, 0}}, {{0, 90, 190}}, {{0, 150, 60}}};
  return colors;
}
