#include <pcl_grasp_envelope/simulation/simulated_scene_layout.h>

namespace
{

using Color = std::array<std::uint8_t, 3>;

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

pcl::SimulatedScene::Surface
surface (const std::string& name, const Color& color)
{
  pcl::SimulatedScene::Surface s;
  s.name = name;
  s.color = color;
  return s;
}

// 4 × 4 m, 2 cm thick, its top at z = 0, reaching well behind the furniture.
pcl::SimulatedScene::Surface
floorSurface ()
{
  auto floor = surface ("floor", {{120, 120, 125}});
  floor.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({4.f, 4.f, 0.02f}), at (0.f, 0.6f, -0.01f));
  return floor;
}

} // namespace

pcl::SimulatedSceneLayout::ConstPtr
pcl::SimulatedSceneLayout::create (SimulatedSceneKind kind)
{
  if (kind == SimulatedSceneKind::SHELF)
    return std::make_shared<SimulatedShelfLayout> ();
  return std::make_shared<SimulatedTableLayout> ();
}

// ------------------------------------------------------------------------------ shelf

void
pcl::SimulatedShelfLayout::build (SimulatedScene& scene) const
{
  const float width = 0.90f, depth = 0.40f, board = 0.02f, height = 1.52f;
  auto shelf = surface ("shelf", {{160, 120, 80}});
  for (float top : {0.10f, 0.45f, 0.80f, 1.15f, 1.50f})
    shelf.mesh.append (grasp_envelope::mesh_primitives::box ({width, depth, board}),
                       at (0.f, 0.5f * depth, top - 0.5f * board));
  for (float side : {-1.f, 1.f})
    shelf.mesh.append (grasp_envelope::mesh_primitives::box ({board, depth, height}),
                       at (side * (0.5f * width + 0.5f * board), 0.5f * depth, 0.5f * height));
  shelf.mesh.append (grasp_envelope::mesh_primitives::box ({width + 2.f * board, 0.01f, height}),
                     at (0.f, depth + 0.005f, 0.5f * height));
  scene.background = {floorSurface (), shelf};
  scene.support_height = 0.80f;
  scene.support_min = Eigen::Vector2f (-0.5f * width + 0.015f, 0.015f);
  scene.support_max = Eigen::Vector2f (0.5f * width - 0.015f, depth - 0.015f);
}

Eigen::Vector2f
pcl::SimulatedShelfLayout::drawTargetPosition (std::mt19937_64& rng, float radius,
                                               const SimulatedScene& scene) const
{
  const Eigen::Vector2f lo = scene.support_min;
  return Eigen::Vector2f (uniform (rng, -0.02f, 0.02f), lo.y () + radius + uniform (rng, 0.08f, 0.10f));
}

// ------------------------------------------------------------------------------ table

void
pcl::SimulatedTableLayout::build (SimulatedScene& scene) const
{
  const float length = 1.2f, depth = 0.8f, top = 0.72f, thickness = 0.03f, leg = 0.05f;
  auto table = surface ("table", {{180, 160, 130}});
  table.mesh.append (grasp_envelope::mesh_primitives::box ({length, depth, thickness}),
                     at (0.f, 0.5f * depth, top - 0.5f * thickness));
  for (float sx : {-1.f, 1.f})
    for (float sy : {0.f, 1.f})
      table.mesh.append (
        grasp_envelope::mesh_primitives::box ({leg, leg, top - thickness}),
        at (sx * (0.5f * length - 0.05f), sy > 0.f ? depth - 0.05f : 0.05f, 0.5f * (top - thickness)));
  scene.background = {floorSurface (), table};
  scene.support_height = top;
  scene.support_min = Eigen::Vector2f (-0.5f * length + 0.03f, 0.03f);
  scene.support_max = Eigen::Vector2f (0.5f * length - 0.03f, depth - 0.03f);
}

Eigen::Vector2f
pcl::SimulatedTableLayout::drawTargetPosition (std::mt19937_64& rng, float radius,
                                               const SimulatedScene& scene) const
{
  const Eigen::Vector2f lo = scene.support_min, hi = scene.support_max;
  return Eigen::Vector2f (uniform (rng, -0.03f, 0.03f),
                          0.5f * (lo.y () + hi.y ()) + uniform (rng, -0.03f, 0.03f));
}
