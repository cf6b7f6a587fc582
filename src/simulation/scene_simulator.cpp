#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/pose_io.h>
#include <pcl_grasp_envelope/raycast/raycast_scene.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>

#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

namespace fs = std::filesystem;

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

using Color = std::array<std::uint8_t, 3>;

// An object built in its own frame: origin at the primitive centre, z up.
struct ObjectModel
{
  pcl::IndexedTriangleMesh mesh;
  pcl::SimulatedPrimitive primitive; // object frame
};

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
recentre (ObjectModel& m, const Eigen::Vector3f& centre)
{
  m.mesh.transform (Eigen::Affine3f (Eigen::Translation3f (-centre)));
}

ObjectModel
makeBottle (std::mt19937_64& rng)
{
  const float r = uniform (rng, 0.030f, 0.036f), h = uniform (rng, 0.20f, 0.25f);
  const float neck = 0.012f, cap = 0.0135f;
  ObjectModel m;
  m.mesh = pcl::grasp_envelope::mesh_primitives::lathe ({{0.f, 0.f},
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
  m.primitive.type = pcl::PrimitiveShape::CYLINDER;
  m.primitive.radius = r;
  m.primitive.height = h;
  return m;
}

ObjectModel
makeMug (std::mt19937_64& rng)
{
  const float r = uniform (rng, 0.038f, 0.045f), h = uniform (rng, 0.085f, 0.105f);
  const float wall = 0.005f, bottom = 0.008f;
  ObjectModel m;
  // Thin-walled hollow cylinder: outer wall, rim, inner wall, inner floor (Sec. IV: the cup's
  // inner and outer walls are both visible).
  m.mesh = pcl::grasp_envelope::mesh_primitives::lathe (
    {{0.f, 0.f}, {r, 0.f}, {r, h}, {r - wall, h}, {r - wall, bottom}, {0.f, bottom}}, 64);
  // Handle: half a torus in the x-z plane, its ends sunk into the wall.
  const float major = 0.3f * h, minor = 0.0065f;
  pcl::IndexedTriangleMesh handle
    = pcl::grasp_envelope::mesh_primitives::torus (major, minor, -0.5f * kPi, 0.5f * kPi, 24, 12);
  Eigen::Affine3f t
    = at (r - minor, 0.f, 0.5f * h) * Eigen::AngleAxisf (0.5f * kPi, Eigen::Vector3f::UnitX ());
  m.mesh.append (handle, t);
  recentre (m, {0.f, 0.f, 0.5f * h});
  m.primitive.type = pcl::PrimitiveShape::CYLINDER;
  m.primitive.radius = r;
  m.primitive.height = h;
  return m;
}

ObjectModel
makeBox (std::mt19937_64& rng)
{
  const Eigen::Vector3f size (uniform (rng, 0.10f, 0.16f), uniform (rng, 0.06f, 0.085f),
                              uniform (rng, 0.10f, 0.20f));
  ObjectModel m;
  m.mesh = pcl::grasp_envelope::mesh_primitives::box (size);
  m.primitive.type = pcl::PrimitiveShape::CYLINDER;
  m.primitive.radius = 0.5f * std::hypot (size.x (), size.y ());
  m.primitive.height = size.z ();
  return m;
}

ObjectModel
makeBall (std::mt19937_64& rng)
{
  const float r = uniform (rng, 0.035f, 0.05f);
  ObjectModel m;
  m.mesh = pcl::grasp_envelope::mesh_primitives::sphere (r, 40, 20);
  m.primitive.type = pcl::PrimitiveShape::SPHERE;
  m.primitive.radius = r;
  return m;
}

ObjectModel
makePlushToy (std::mt19937_64& rng)
{
  const float s = uniform (rng, 0.9f, 1.15f);
  ObjectModel m;
  auto part = [&] (const Eigen::Vector3f& radii, const Eigen::Vector3f& centre)
  {
    m.mesh.append (pcl::grasp_envelope::mesh_primitives::ellipsoid (s * radii, 28, 14),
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
  const auto b = m.mesh.bounds ();
  const Eigen::Vector3f centre = 0.5f * (b.first + b.second);
  recentre (m, centre);
  float radius = 0.f;
  for (const auto& v : m.mesh.vertices)
    radius = std::max (radius, v.norm ());
  m.primitive.type = pcl::PrimitiveShape::SPHERE;
  m.primitive.radius = radius;
  return m;
}

ObjectModel
makeBrickStack (std::mt19937_64& rng)
{
  // Duplo 2 × 4 bricks (63.8 × 31.8 × 19.2 mm, studs Ø 9.4 mm × 4.5 mm).
  const Eigen::Vector3f brick (0.0638f, 0.0318f, 0.0192f);
  const int n = std::uniform_int_distribution<int> (2, 4) (rng);
  ObjectModel m;
  float z = 0.f;
  Eigen::Affine3f top = Eigen::Affine3f::Identity ();
  for (int i = 0; i < n; ++i)
  {
    // Each brick rotated by 0° or 90° and shifted by a stud pitch, like a child's stack.
    const bool turn = std::uniform_int_distribution<int> (0, 1) (rng) == 1;
    const float shift = 0.016f * static_cast<float> (std::uniform_int_distribution<int> (-1, 1) (rng));
    top = at (turn ? 0.f : shift, turn ? shift : 0.f, z + 0.5f * brick.z ())
          * Eigen::AngleAxisf (turn ? 0.5f * kPi : 0.f, Eigen::Vector3f::UnitZ ());
    m.mesh.append (pcl::grasp_envelope::mesh_primitives::box (brick), top);
    z += brick.z ();
  }
  for (int sx = 0; sx < 4; ++sx)
    for (int sy = 0; sy < 2; ++sy)
      m.mesh.append (pcl::grasp_envelope::mesh_primitives::cylinder (0.0047f, 0.0045f, 16),
                     top * at (-0.024f + 0.016f * sx, -0.008f + 0.016f * sy, 0.5f * brick.z ()));
  const auto b = m.mesh.bounds ();
  const Eigen::Vector3f centre (0.5f * (b.first.x () + b.second.x ()), 0.5f * (b.first.y () + b.second.y ()),
                                0.5f * (b.first.z () + b.second.z ()));
  recentre (m, centre);
  float radius = 0.f;
  for (const auto& v : m.mesh.vertices)
    radius = std::max (radius, v.head<2> ().norm ());
  m.primitive.type = pcl::PrimitiveShape::CYLINDER;
  m.primitive.radius = radius;
  m.primitive.height = b.second.z () - b.first.z ();
  return m;
}

ObjectModel
makeObject (pcl::SimulatedObjectKind kind, std::mt19937_64& rng)
{
  switch (kind)
  {
  case pcl::SimulatedObjectKind::BOTTLE:
    return makeBottle (rng);
  case pcl::SimulatedObjectKind::MUG:
    return makeMug (rng);
  case pcl::SimulatedObjectKind::BOX:
    return makeBox (rng);
  case pcl::SimulatedObjectKind::BALL:
    return makeBall (rng);
  case pcl::SimulatedObjectKind::PLUSH_TOY:
    return makePlushToy (rng);
  case pcl::SimulatedObjectKind::BRICK_STACK:
    return makeBrickStack (rng);
  }
  return makeBox (rng);
}

Color
objectColor (pcl::SimulatedObjectKind kind, std::mt19937_64& rng)
{
  static const std::vector<Color> bottle{{{40, 120, 200}}, {{60, 170, 90}}, {{220, 220, 230}}};
  static const std::vector<Color> mug{{{200, 40, 40}}, {{240, 240, 235}}, {{40, 60, 140}}};
  static const std::vector<Color> box{{{190, 150, 100}}, {{170, 130, 80}}};
  static const std::vector<Color> ball{{{240, 200, 30}}, {{230, 90, 30}}, {{60, 180, 220}}};
  static const std::vector<Color> plush{{{150, 100, 60}}, {{210, 180, 140}}};
  static const std::vector<Color> bricks{{{210, 30, 30}}, {{250, 200, 0}}, {{0, 90, 190}}, {{0, 150, 60}}};
  const std::vector<Color>* palette = &box;
  switch (kind)
  {
  case pcl::SimulatedObjectKind::BOTTLE:
    palette = &bottle;
    break;
  case pcl::SimulatedObjectKind::MUG:
    palette = &mug;
    break;
  case pcl::SimulatedObjectKind::BOX:
    palette = &box;
    break;
  case pcl::SimulatedObjectKind::BALL:
    palette = &ball;
    break;
  case pcl::SimulatedObjectKind::PLUSH_TOY:
    palette = &plush;
    break;
  case pcl::SimulatedObjectKind::BRICK_STACK:
    palette = &bricks;
    break;
  }
  return (*palette)[std::uniform_int_distribution<std::size_t> (0, palette->size () - 1) (rng)];
}

pcl::SimulatedScene::Surface
surface (const std::string& name, const Color& color)
{
  pcl::SimulatedScene::Surface s;
  s.name = name;
  s.color = color;
  return s;
}

// Shelf unit: inner width 0.9 m, depth 0.4 m, boards (2 cm) with tops at 0.10 … 1.50 m, side
// walls and a back panel; objects go on the board whose top is at 0.80 m.
void
buildShelf (pcl::SimulatedScene& scene)
{
  const float width = 0.90f, depth = 0.40f, board = 0.02f, height = 1.52f;
  auto floor = surface ("floor", {{120, 120, 125}});
  floor.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({4.f, 4.f, 0.02f}), at (0.f, 0.6f, -0.01f));
  auto shelf = surface ("shelf", {{160, 120, 80}});
  for (float top : {0.10f, 0.45f, 0.80f, 1.15f, 1.50f})
    shelf.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({width, depth, board}),
                       at (0.f, 0.5f * depth, top - 0.5f * board));
  for (float side : {-1.f, 1.f})
    shelf.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({board, depth, height}),
                       at (side * (0.5f * width + 0.5f * board), 0.5f * depth, 0.5f * height));
  shelf.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({width + 2.f * board, 0.01f, height}),
                     at (0.f, depth + 0.005f, 0.5f * height));
  scene.background = {floor, shelf};
  scene.support_height = 0.80f;
  scene.support_min = Eigen::Vector2f (-0.5f * width + 0.015f, 0.015f);
  scene.support_max = Eigen::Vector2f (0.5f * width - 0.015f, depth - 0.015f);
}

// Table: 1.2 × 0.8 m top at 0.72 m on four legs.
void
buildTable (pcl::SimulatedScene& scene)
{
  const float length = 1.2f, depth = 0.8f, top = 0.72f, thickness = 0.03f, leg = 0.05f;
  auto floor = surface ("floor", {{120, 120, 125}});
  floor.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({4.f, 4.f, 0.02f}), at (0.f, 0.6f, -0.01f));
  auto table = surface ("table", {{180, 160, 130}});
  table.mesh.append (pcl::grasp_envelope::mesh_primitives::box ({length, depth, thickness}),
                     at (0.f, 0.5f * depth, top - 0.5f * thickness));
  for (float sx : {-1.f, 1.f})
    for (float sy : {0.f, 1.f})
      table.mesh.append (
        pcl::grasp_envelope::mesh_primitives::box ({leg, leg, top - thickness}),
        at (sx * (0.5f * length - 0.05f), sy > 0.f ? depth - 0.05f : 0.05f, 0.5f * (top - thickness)));
  scene.background = {floor, table};
  scene.support_height = top;
  scene.support_min = Eigen::Vector2f (-0.5f * length + 0.03f, 0.03f);
  scene.support_max = Eigen::Vector2f (0.5f * length - 0.03f, depth - 0.03f);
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

std::string
pcl::simulatedObjectKindName (SimulatedObjectKind kind)
{
  switch (kind)
  {
  case SimulatedObjectKind::BOTTLE:
    return "bottle";
  case SimulatedObjectKind::MUG:
    return "mug";
  case SimulatedObjectKind::BOX:
    return "box";
  case SimulatedObjectKind::BALL:
    return "ball";
  case SimulatedObjectKind::PLUSH_TOY:
    return "plush_toy";
  case SimulatedObjectKind::BRICK_STACK:
    return "brick_stack";
  }
  return "unknown";
}

bool
pcl::objectKindFromString (const std::string& name, SimulatedObjectKind& kind)
{
  for (auto k : {SimulatedObjectKind::BOTTLE, SimulatedObjectKind::MUG, SimulatedObjectKind::BOX,
                 SimulatedObjectKind::BALL, SimulatedObjectKind::PLUSH_TOY, SimulatedObjectKind::BRICK_STACK})
    if (simulatedObjectKindName (k) == name)
    {
      kind = k;
      return true;
    }
  return false;
}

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

bool
pcl::SceneSimulator::fail (const std::string& reason)
{
  last_error_ = reason;
  PCL_ERROR ("[pcl::SceneSimulator] %s\n", reason.c_str ());
  return false;
}

bool
pcl::SceneSimulator::validate ()
{
  std::string why;
  if (num_objects_ < 1 || num_objects_ > kMaxObjects)
    return fail ("the number of objects must be in [1, " + std::to_string (kMaxObjects) + "], got "
                 + std::to_string (num_objects_));
  if (camera_mode_ == SimulatedCameraMode::HANDHELD && (num_frames_ < 1 || num_frames_ > 10000))
    return fail ("the number of hand-held frames must be in [1, 10000], got " + std::to_string (num_frames_));
  if (!intrinsics_.isValid (&why))
    return fail ("invalid intrinsics: " + why);
  if (static_cast<std::size_t> (intrinsics_.width) * intrinsics_.height > 16u * 1024u * 1024u)
    return fail ("the image size " + std::to_string (intrinsics_.width) + " x "
                 + std::to_string (intrinsics_.height) + " is too large (at most 16 Mpixel)");
  const DepthNoiseModel& m = noise_model_;
  if (!(m.min_range >= 0.f) || !(m.max_range > m.min_range) || !std::isfinite (m.max_range))
    return fail ("the noise model's range must satisfy 0 <= min_range < max_range < infinity");
  if (!(m.baseline > 0.f) || m.subpixel_steps < 1)
    return fail ("the noise model's baseline and subpixel steps must be positive");
  for (float p : {m.edge_dropout, m.random_dropout})
    if (!(p >= 0.f && p <= 1.f))
      return fail ("dropout probabilities must be in [0, 1]");
  return true;
}

bool
pcl::SceneSimulator::generateLayout (SimulatedScene& scene)
{
  if (!validate ())
    return false;
  scene = SimulatedScene ();
  scene.kind = kind_;
  scene.seed = seed_;
  scene.intrinsics = intrinsics_;
  scene.noise = noise_;
  scene.noise_model = noise_model_;
  if (kind_ == SimulatedSceneKind::SHELF)
    buildShelf (scene);
  else
    buildTable (scene);

  std::mt19937_64 rng (seed_);
  // Kinds: the target first, then the others shuffled, cycling when more are asked for.
  std::vector<SimulatedObjectKind> others{SimulatedObjectKind::BOTTLE,    SimulatedObjectKind::MUG,
                                          SimulatedObjectKind::BOX,       SimulatedObjectKind::BALL,
                                          SimulatedObjectKind::PLUSH_TOY, SimulatedObjectKind::BRICK_STACK};
  others.erase (std::remove (others.begin (), others.end (), target_kind_), others.end ());
  std::shuffle (others.begin (), others.end (), rng);
  others.push_back (target_kind_);

  // Shelves are cluttered (2 cm between footprints), tables spaced apart (8 cm); the target keeps
  // 6 cm to everything so the fingers fit, and nothing stands between it and the open side.
  const bool shelf = kind_ == SimulatedSceneKind::SHELF;
  const float gap = shelf ? 0.02f : 0.08f, target_gap = 0.06f;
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
      ObjectModel model = makeObject (kind, rng);
      float radius, z_min;
      Eigen::Vector3f size;
      footprint (model.mesh, radius, z_min, size);
      bool placed = false;
      Eigen::Vector2f xy;
      for (int attempt = 0; attempt < 1000 && !placed; ++attempt)
      {
        if (i == 0)
          xy = shelf ? Eigen::Vector2f (uniform (rng, -0.02f, 0.02f),
                                        lo.y () + radius + uniform (rng, 0.08f, 0.10f))
                     : Eigen::Vector2f (uniform (rng, -0.03f, 0.03f),
                                        0.5f * (lo.y () + hi.y ()) + uniform (rng, -0.03f, 0.03f));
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
      object.color = objectColor (kind, rng);
      object.primitive = model.primitive;
      object.primitive.center = object.pose.translation ();
      object.primitive.axis = Eigen::Vector3f::UnitZ ();
      object.mesh = model.mesh;
      object.mesh.transform (Eigen::Affine3f (object.pose.matrix ()));
      scene.objects.push_back (std::move (object));
    }
    if (failed_index < 0)
      break;
  }
  if (failed_index >= 0)
    return fail ("could not place object " + std::to_string (failed_index + 1) + " ("
                 + simulatedObjectKindName (failed_kind) + ") on the " + (shelf ? "shelf board" : "table")
                 + " without overlap; use fewer than " + std::to_string (num_objects_) + " objects");
  scene.target_id = 1;
  return true;
}

std::vector<Eigen::Isometry3f>
pcl::SceneSimulator::cameraPoses (const SimulatedScene& scene) const
{
  std::vector<Eigen::Isometry3f> poses;
  const SimulatedObject* target = scene.object (scene.target_id);
  const Eigen::Vector3f centre
    = target ? target->primitive.center : Eigen::Vector3f (0.f, 0.2f, scene.support_height + 0.1f);
  auto around = [&] (const Eigen::Vector3f& look, float yaw, float elevation, float distance)
  {
    const Eigen::Vector3f dir (std::sin (yaw) * std::cos (elevation), -std::cos (yaw) * std::cos (elevation),
                               std::sin (elevation));
    return lookAtCameraPose (look + distance * dir, look);
  };
  const float deg = kPi / 180.f;
  if (camera_mode_ == SimulatedCameraMode::ROBOT)
  {
    // Sec. IV-B: the gripper-mounted camera visits three predefined observation poses.
    poses.push_back (around (centre, -30.f * deg, 30.f * deg, 0.75f));
    poses.push_back (around (centre, 0.f, 40.f * deg, 0.70f));
    poses.push_back (around (centre, 30.f * deg, 30.f * deg, 0.75f));
    return poses;
  }
  // Hand-held: an arc across the front, with slow wobble in height and distance and a few
  // millimetres of shake, looking at the middle of the support area.
  std::mt19937_64 rng (seed_ ^ 0x68616E6448656C64ULL);
  const float phase1 = uniform (rng, 0.f, 2.f * kPi), phase2 = uniform (rng, 0.f, 2.f * kPi);
  const Eigen::Vector3f look (0.5f * (scene.support_min.x () + scene.support_max.x ()),
                              0.5f * (scene.support_min.y () + scene.support_max.y ()) - 0.05f,
                              scene.support_height + 0.08f);
  std::normal_distribution<float> shake (0.f, 0.003f);
  for (int i = 0; i < num_frames_; ++i)
  {
    const float s = num_frames_ > 1 ? static_cast<float> (i) / (num_frames_ - 1) : 0.5f;
    const float yaw = (-40.f + 80.f * s) * deg;
    const float elevation = (32.f + 8.f * std::sin (2.f * kPi * s + phase1)) * deg;
    const float distance = 0.85f + 0.05f * std::sin (3.f * kPi * s + phase2);
    Eigen::Isometry3f pose = around (look, yaw, elevation, distance);
    pose.translation () += Eigen::Vector3f (shake (rng), shake (rng), shake (rng));
    poses.push_back (pose);
  }
  return poses;
}

namespace
{

// Embree scene of a layout, with the color of each geometry.
struct RenderScene
{
  pcl::RaycastScene scene;
  std::vector<Color> colors; // by geometry id
};

void
buildRenderScene (const pcl::SimulatedScene& s, RenderScene& r)
{
  auto add = [&r] (const pcl::IndexedTriangleMesh& mesh, std::uint32_t label, const Color& color)
  {
    const std::uint32_t id = r.scene.addMesh (mesh.vertices, mesh.triangles, label);
    if (r.colors.size () <= id)
      r.colors.resize (id + 1);
    r.colors[id] = color;
  };
  for (const auto& b : s.background)
    add (b.mesh, 0, b.color);
  for (const auto& o : s.objects)
    add (o.mesh, o.id, o.color);
  r.scene.commit ();
}

bool
render (const pcl::SimulatedScene& s, const RenderScene& r, const Eigen::Isometry3f& camera_to_map,
        std::size_t frame_index, pcl::PointCloud<pcl::PointXYZRGBL>& cloud)
{
  const pcl::CameraIntrinsics& k = s.intrinsics;
  std::vector<pcl::RaycastScene::Hit> hits;
  r.scene.castCamera (k, camera_to_map, hits);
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
  pcl::DepthNoiseModel model = s.noise_model;
  if (!s.noise)
  {
    // Noise off: the clean depth, only the sensor's range limits remain.
    model.axial_noise = model.quantize = false;
    model.edge_dropout = model.random_dropout = 0.f;
    model.max_incidence_angle = kPi;
  }
  std::seed_seq seq{static_cast<std::uint32_t> (s.seed), static_cast<std::uint32_t> (s.seed >> 32),
                    static_cast<std::uint32_t> (frame_index), 0x6e6f6973u};
  std::mt19937_64 rng (seq);
  std::vector<float> noisy;
  model.apply (k, depth, incidence, rng, noisy);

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
      const Color& c = r.colors[hits[i].geometry_id];
      p.r = c[0];
      p.g = c[1];
      p.b = c[2];
    }
  return true;
}

} // namespace

bool
pcl::SceneSimulator::renderFrame (const SimulatedScene& scene, const Eigen::Isometry3f& camera_to_map,
                                  std::size_t frame_index, pcl::PointCloud<pcl::PointXYZRGBL>& cloud)
{
  std::string why;
  if (!scene.intrinsics.isValid (&why))
    return fail ("invalid intrinsics: " + why);
  if (!isRigidTransform (camera_to_map, 1e-3f, &why))
    return fail ("the camera pose is not rigid: " + why);
  RenderScene r;
  buildRenderScene (scene, r);
  return render (scene, r, camera_to_map, frame_index, cloud);
}

bool
pcl::SceneSimulator::compute (SimulatedScene& scene)
{
  if (!generateLayout (scene))
    return false;
  RenderScene r;
  buildRenderScene (scene, r);
  const auto poses = cameraPoses (scene);
  for (std::size_t i = 0; i < poses.size (); ++i)
  {
    SimulatedFrame frame;
    frame.cloud.reset (new pcl::PointCloud<pcl::PointXYZRGBL>);
    frame.camera_to_map = poses[i];
    frame.timestamp = static_cast<double> (i) / 30.0;
    if (!render (scene, r, poses[i], i, *frame.cloud))
      return false;
    scene.frames.push_back (std::move (frame));
  }
  return true;
}

std::vector<pcl::SensorFrame>
pcl::toFrames (const SimulatedScene& scene)
{
  std::vector<SensorFrame> frames;
  for (std::size_t i = 0; i < scene.frames.size (); ++i)
  {
    SensorFrame f;
    f.cloud = scene.frames[i].cloud;
    f.has_pose = true;
    f.camera_to_map = scene.frames[i].camera_to_map;
    f.intrinsics = scene.intrinsics;
    f.timestamp = scene.frames[i].timestamp;
    f.source_path = "simulator:frame-" + std::to_string (i);
    f.index = f.file_index = i;
    frames.push_back (std::move (f));
  }
  return frames;
}

pcl::PolygonMesh
pcl::SimulatedScene::toPolygonMesh () const
{
  std::vector<const IndexedTriangleMesh*> meshes;
  std::vector<Color> colors;
  for (const auto& b : background)
  {
    meshes.push_back (&b.mesh);
    colors.push_back (b.color);
  }
  for (const auto& o : objects)
  {
    meshes.push_back (&o.mesh);
    colors.push_back (o.color);
  }
  return pcl::toPolygonMesh (meshes, colors);
}

std::string
pcl::SimulatedScene::groundTruthJSON (const std::vector<std::string>& frame_files) const
{
  using nlohmann::json;
  // Micrometre / micro-radian precision is plenty and keeps the file readable.
  auto num
    = [] (float x) { return std::round (static_cast<double> (x) * 1e6) / 1e6 + 0.0; }; // + 0.0: no "-0"
  auto vec = [num] (const Eigen::Vector3f& v) {
    return json::array ({num (v.x ()), num (v.y ()), num (v.z ())});
  };
  auto pose = [num] (const Eigen::Isometry3f& p)
  {
    json a = json::array ();
    for (float x : pcl::poseToVector (p))
      a.push_back (num (x));
    return a;
  };
  json j;
  j["format"] = "pcl_grasp_envelope/simulated_scene/1";
  j["frame"] = "map";
  j["scene"] = kind == SimulatedSceneKind::SHELF ? "shelf" : "table";
  j["seed"] = seed;
  j["target_id"] = target_id;
  j["support"] = {{"height", support_height},
                  {"min", {support_min.x (), support_min.y ()}},
                  {"max", {support_max.x (), support_max.y ()}}};
  j["intrinsics"] = {{"fx", intrinsics.fx}, {"fy", intrinsics.fy},       {"cx", intrinsics.cx},
                     {"cy", intrinsics.cy}, {"width", intrinsics.width}, {"height", intrinsics.height}};
  j["noise"] = {{"enabled", noise},
                {"model", "Nguyen2012 axial + disparity quantization + edge/grazing dropouts"},
                {"min_range", noise_model.min_range},
                {"max_range", noise_model.max_range},
                {"baseline", noise_model.baseline},
                {"subpixel_steps", noise_model.subpixel_steps},
                {"edge_dropout", noise_model.edge_dropout},
                {"random_dropout", noise_model.random_dropout}};
  json objs = json::array ();
  for (const auto& o : objects)
  {
    json prim;
    prim["type"] = o.primitive.type == PrimitiveShape::CYLINDER ? "cylinder" : "sphere";
    prim["center"] = vec (o.primitive.center);
    prim["radius"] = num (o.primitive.radius);
    if (o.primitive.type == PrimitiveShape::CYLINDER)
    {
      prim["axis"] = vec (o.primitive.axis);
      prim["height"] = num (o.primitive.height);
    }
    objs.push_back ({{"id", o.id},
                     {"kind", simulatedObjectKindName (o.kind)},
                     {"pose", pose (o.pose)},
                     {"size", vec (o.size)},
                     {"footprint_radius", num (o.footprint_radius)},
                     {"color", {o.color[0], o.color[1], o.color[2]}},
                     {"primitive", prim},
                     {"mesh", "object-" + std::to_string (o.id) + ".ply"},
                     {"num_triangles", o.mesh.triangles.size ()}});
  }
  j["objects"] = objs;
  json frames_json = json::array ();
  for (std::size_t i = 0; i < frames.size (); ++i)
  {
    json f
      = {{"index", i}, {"timestamp", frames[i].timestamp}, {"camera_to_map", pose (frames[i].camera_to_map)}};
    if (i < frame_files.size ())
      f["file"] = frame_files[i];
    frames_json.push_back (f);
  }
  j["frames"] = frames_json;
  return j.dump (2);
}

bool
pcl::writeSimulatedScene (const SimulatedScene& scene, const std::string& directory, std::string* why,
                          bool depth_png)
{
  auto fail = [why] (const std::string& reason)
  {
    if (why)
      *why = reason;
    return false;
  };
  std::error_code ec;
  fs::create_directories (directory, ec);
  if (ec || !fs::is_directory (directory))
    return fail ("cannot create the output directory " + directory + (ec ? ": " + ec.message () : ""));
  if (depth_png)
  {
    fs::create_directories (fs::path (directory) / "depth", ec);
    if (ec)
      return fail ("cannot create " + (fs::path (directory) / "depth").string () + ": " + ec.message ());
  }
  std::vector<std::string> files;
  std::vector<StampedPose> poses;
  std::string reason;
  for (std::size_t i = 0; i < scene.frames.size (); ++i)
  {
    char stem[32];
    std::snprintf (stem, sizeof (stem), "frame-%06zu", i);
    const std::string name = std::string (stem) + ".pcd";
    const std::string path = (fs::path (directory) / name).string ();
    if (pcl::io::savePCDFileBinaryCompressed (path, *scene.frames[i].cloud) != 0)
      return fail ("cannot write " + path);
    files.push_back (name);
    poses.push_back ({scene.frames[i].timestamp, scene.frames[i].camera_to_map});
    if (depth_png)
    {
      const fs::path base = fs::path (directory) / "depth" / stem;
      RawDepthImage image;
      if (!cloudToDepthImage (*scene.frames[i].cloud, 1000.f, image, &reason)
          || !writeDepthPNG (base.string () + ".depth.png", image, &reason)
          || !writePoseMatrixFile (base.string () + ".pose.txt", scene.frames[i].camera_to_map, &reason))
        return fail (reason);
    }
  }
  if (!writeTUMPoses ((fs::path (directory) / "poses.txt").string (), poses, &reason))
    return fail (reason);
  const std::string mesh_path = (fs::path (directory) / "scene_mesh.ply").string ();
  if (pcl::io::savePLYFileBinary (mesh_path, scene.toPolygonMesh ()) != 0)
    return fail ("cannot write " + mesh_path);
  for (const auto& o : scene.objects)
  {
    const std::string path = (fs::path (directory) / ("object-" + std::to_string (o.id) + ".ply")).string ();
    if (pcl::io::savePLYFileBinary (path, pcl::toPolygonMesh ({&o.mesh}, {o.color})) != 0)
      return fail ("cannot write " + path);
  }
  const std::string json_path = (fs::path (directory) / "ground_truth.json").string ();
  std::ofstream out (json_path);
  if (!out)
    return fail ("cannot write " + json_path);
  out << scene.groundTruthJSON (files) << "\n";
  out.close ();
  if (!out)
    return fail ("write error on " + json_path);
  return true;
}
