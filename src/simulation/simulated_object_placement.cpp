#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/simulation/simulated_object_model.h>
#include <pcl_grasp_envelope/simulation/simulated_object_placement.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

float
uniform (std::mt19937_64& rng, float lo, float hi)
{
  return std::uniform_real_distribution<float> (lo, hi) (rng);
}

// Largest horizontal distance of a model's vertices from its vertical axis, and its z range.
void
footprint (const pcl::IndexedTriangleMesh& mesh, float& radius, float& z_min, Eigen::Vector3f& size)
{
  radius = 0.f;
  for (const auto& v : mesh.vertices)
    radius = std::max (radius, v.head<2> ().norm ());
  const auto b = mesh.bounds ();
  z_min = b.first.z ();
  size = b.second - b.first;
}

} // namespace

bool
pcl::SimulatedObjectPlacement::place (const SimulatedSceneLayout& layout, SimulatedScene& scene)
{
  last_error_.clear ();
  std::mt19937_64 rng (seed_);
  // Kinds: the target first, then the others shuffled, cycling when more are asked for.
  std::vector<SimulatedObjectKind> others{SimulatedObjectKind::BOTTLE,    SimulatedObjectKind::MUG,
                                          SimulatedObjectKind::BOX,       SimulatedObjectKind::BALL,
                                          SimulatedObjectKind::PLUSH_TOY, SimulatedObjectKind::BRICK_STACK};
  others.erase (std::remove (others.begin (), others.end (), target_kind_), others.end ());
  std::shuffle (others.begin (), others.end (), rng);
  others.push_back (target_kind_);

  // The target keeps kTargetGap to everything so the fingers fit, and nothing stands between
  // it and the open side.
  const float gap = layout.getObjectGap (), target_gap = kTargetGap;
  const Eigen::Vector2f lo = scene.support_min, hi = scene.support_max;
  // Random sequential placement can jam; start over (deterministically) a few times before
  // reporting that the objects do not fit.
  SimulatedObjectKind failed_kind = target_kind_;
  int failed_index = -1;
  for (int restart = 0; restart < 30; ++restart)
  {
    if (restart > 0)
    {
      std::seed_seq seq{static_cast<std::uint32_t> (seed_), static_cast<std::uint32_t> (seed_ >> 32),
                        static_cast<std::uint32_t> (restart)};
      rng.seed (seq);
    }
    scene.objects.clear ();
    failed_index = -1;
    for (int i = 0; i < num_objects_; ++i)
    {
      const SimulatedObjectKind kind = i == 0 ? target_kind_ : others[(i - 1) % others.size ()];
      const SimulatedObjectModel::ConstPtr model = SimulatedObjectModel::create (kind);
      SimulatedObjectShape shape = model->generate (rng);
      float radius, z_min;
      Eigen::Vector3f size;
      footprint (shape.mesh, radius, z_min, size);
      bool placed = false;
      Eigen::Vector2f xy;
      for (int attempt = 0; attempt < 1000 && !placed; ++attempt)
      {
        if (i == 0)
          xy = layout.drawTargetPosition (rng, radius, scene);
        else
          xy = Eigen::Vector2f (uniform (rng, lo.x () + radius, hi.x () - radius),
                                uniform (rng, lo.y () + radius, hi.y () - radius));
        if (xy.x () - radius < lo.x () || xy.x () + radius > hi.x () || xy.y () - radius < lo.y ()
            || xy.y () + radius > hi.y ())
          continue;
        placed = true;
        for (const auto& o : scene.objects)
        {
          const Eigen::Vector2f oxy = o.pose.translation ().head<2> ();
          const float need = radius + o.footprint_radius + (o.id == 1 ? target_gap : gap);
          if ((xy - oxy).norm () < need)
            placed = false;
          // Keep the space between the target and the open side (−y) clear.
          if (o.id == 1 && xy.y () < oxy.y ()
              && std::abs (xy.x () - oxy.x ()) < radius + o.footprint_radius + target_gap)
            placed = false;
        }
      }
      if (!placed)
      {
        failed_kind = kind;
        failed_index = i;
        break;
      }
      const float yaw = uniform (rng, -kPi, kPi);
      SimulatedObject object;
      object.id = static_cast<std::uint32_t> (i + 1);
      object.kind = kind;
      object.pose = Eigen::Isometry3f::Identity ();
      object.pose.translation () = Eigen::Vector3f (xy.x (), xy.y (), scene.support_height - z_min);
      object.pose.linear () = Eigen::AngleAxisf (yaw, Eigen::Vector3f::UnitZ ()).toRotationMatrix ();
      object.size = size;
      object.footprint_radius = radius;
      object.color = model->drawColor (rng);
      object.primitive = shape.primitive;
      object.primitive.center = object.pose.translation ();
      object.primitive.axis = Eigen::Vector3f::UnitZ ();
      object.mesh = std::move (shape.mesh);
      object.mesh.transform (Eigen::Affine3f (object.pose.matrix ()));
      scene.objects.push_back (std::move (object));
    }
    if (failed_index < 0)
      break;
  }
  if (failed_index >= 0)
    return grasp_envelope::reportError ("pcl::SimulatedObjectPlacement::place",
                                        "could not place object " + std::to_string (failed_index + 1) + " ("
                                          + simulatedObjectKindName (failed_kind) + ") on the "
                                          + layout.getSupportName () + " without overlap; use fewer than "
                                          + std::to_string (num_objects_) + " objects",
                                        &last_error_);
  scene.target_id = 1;
  return true;
}
