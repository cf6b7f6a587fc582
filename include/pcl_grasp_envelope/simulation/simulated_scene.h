#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/primitive_shape.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/simulation/depth_noise_model.h>
#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Kind of simulated scene. */
enum class SimulatedSceneKind
{
  SHELF, ///< a shelf unit (boards, side walls, back panel); objects on one board, moderate clutter
  TABLE  ///< a table with legs; objects spaced apart
};

/** \brief The paper's kinds of objects (Sec. IV-B), approximated from primitives. */
enum class SimulatedObjectKind
{
  BOTTLE,      ///< cylinder with shoulder and neck (cylindrical primitive)
  MUG,         ///< thin-walled hollow cylinder with a handle (cylindrical primitive)
  BOX,         ///< cardboard box (cylindrical primitive, bounding)
  BALL,        ///< sphere (spherical primitive)
  PLUSH_TOY,   ///< teddy: compound of ellipsoids (spherical primitive, bounding)
  BRICK_STACK, ///< stack of toy bricks (cylindrical primitive, bounding)
  PIG_TOY      ///< pig-like plush toy: compound of ellipsoids (spherical primitive, bounding)
};

/** \brief "bottle", "mug", "box", "ball", "plush_toy", "brick_stack", "pig_toy". */
std::string simulatedObjectKindName (SimulatedObjectKind kind);

/** \brief Inverse of simulatedObjectKindName(); false when \a name is not a kind (a lookup,
 * nothing is logged). */
bool objectKindFromString (const std::string& name, SimulatedObjectKind& kind);

/** \brief The grasp-envelope primitive an object should get: a cylinder (axis, radius, height)
 * or a sphere (radius), map frame, metres. For the bottle and mug the cylinder is the body
 * (the mug without its handle); for box and brick stack the bounding cylinder about the
 * vertical axis; for ball the sphere; for the plush toy and the pig toy the bounding sphere. */
struct SimulatedPrimitive
{
  PrimitiveShape type = PrimitiveShape::CYLINDER;    ///< cylinder or sphere
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< centre of the cylinder (mid height) or sphere
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ ();  ///< cylinder axis (unit; up for spheres)
  float radius = 0.f;                                ///< metres
  float height = 0.f;                                ///< cylinder height (0 for spheres), metres
};

/** \brief One object of a simulated scene, with its ground truth. */
struct SimulatedObject
{
  std::uint32_t id = 0;                                ///< instance id (≥ 1; 0 is background) = cloud label
  SimulatedObjectKind kind = SimulatedObjectKind::BOX; ///< what the object is
  /** \brief Object frame in the map: origin at the primitive centre, z up (the object's axis), yaw random. */
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  SimulatedPrimitive primitive; ///< the primitive it should get, map frame
  /** \brief Full size of the object's bounding box in the object frame, metres. */
  Eigen::Vector3f size = Eigen::Vector3f::Zero ();
  /** \brief Largest horizontal distance of the mesh from the object axis (footprint radius, incl. handle). */
  float footprint_radius = 0.f;
  std::array<std::uint8_t, 3> color{{200, 200, 200}}; ///< RGB of its points and mesh
  /** \brief Exact triangle mesh, map frame (for exact collision checks). */
  IndexedTriangleMesh mesh;
};

/** \brief One rendered frame. */
struct SimulatedFrame
{
  /** \brief Organized cloud in the camera optical frame, metres; label = instance id (0 background),
   * color = the object's color; NaN where the sensor gives no measurement. */
  pcl::PointCloud<pcl::PointXYZRGBL>::Ptr cloud;
  /** \brief Camera optical frame → map frame. */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
  double timestamp = 0.0; ///< seconds (frames at 30 Hz)
};

/** \brief A generated scene: the layout with its ground truth and the rendered frames. Map frame:
 * z up, the floor at z = 0, the scene's open side facing −y (cameras stand at y < 0). */
struct SimulatedScene
{
  using Ptr = std::shared_ptr<SimulatedScene>;            ///< shared pointer to a scene
  using ConstPtr = std::shared_ptr<const SimulatedScene>; ///< shared pointer to a const scene

  SimulatedSceneKind kind = SimulatedSceneKind::SHELF; ///< shelf or table
  std::uint64_t seed = 1;                              ///< the seed it was generated from
  std::vector<SimulatedObject> objects;                ///< objects[i].id == i + 1
  /** \brief A part of the background: floor, shelf or table (map frame, label 0). */
  struct Surface
  {
    std::string name;                                   ///< "floor", "shelf" or "table"
    IndexedTriangleMesh mesh;                           ///< closed solids, map frame
    std::array<std::uint8_t, 3> color{{150, 150, 150}}; ///< RGB of its points and mesh
  };
  /** \brief Background parts (label 0). */
  std::vector<Surface> background;
  /** \brief Height of the support surface the objects rest on, metres. */
  float support_height = 0.f;
  /** \brief The support area (x, y ranges) objects were placed in, metres. */
  Eigen::Vector2f support_min = Eigen::Vector2f::Zero ();
  /** \brief Upper end of the support area (see support_min), metres. */
  Eigen::Vector2f support_max = Eigen::Vector2f::Zero ();
  /** \brief The designated target (an instance id): graspable by a ~10 cm two-finger gripper from the open
   * side. */
  std::uint32_t target_id = 0;
  CameraIntrinsics intrinsics;        ///< of every frame
  bool noise = true;                  ///< whether the frames were rendered with noise_model
  DepthNoiseModel noise_model;        ///< the sensor model of the frames
  std::vector<SimulatedFrame> frames; ///< the rendered frames, in camera-path order

  /** \brief The object with instance id \a id, or null. */
  const SimulatedObject* object (std::uint32_t id) const
  {
    return id >= 1 && id <= objects.size () ? &objects[id - 1] : nullptr;
  }

  /** \brief All meshes (background first, then the objects) as one pcl::PolygonMesh with colors. */
  pcl::PolygonMesh toPolygonMesh () const;

  /** \brief The ground truth as JSON text (format "pcl_grasp_envelope/simulated_scene/1"; see
   * SimulatedSceneWriter), the frames naming \a frame_files where given. */
  std::string groundTruthJSON (const std::vector<std::string>& frame_files = {}) const;
};

/** \brief The rendered frames of \a scene as pcl::SensorFrame (the form FrameSequence gives), so a
 * pipeline treats the simulator like a recorded sequence without files. Clouds are shared,
 * not copied; source_path is "simulator:frame-N"; poses and the scene's intrinsics are given. */
std::vector<SensorFrame> toFrames (const SimulatedScene& scene);

} // namespace pcl
