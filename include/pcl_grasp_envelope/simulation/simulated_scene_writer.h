#pragma once

#include <pcl_grasp_envelope/simulation/simulated_scene.h>

#include <string>
#include <vector>

namespace pcl
{

/** \brief Writes a simulated scene and its ground truth into a directory (created if needed):
 * - `frame-NNNNNN.pcd` per frame (binary compressed, PointXYZRGBL, label = instance id);
 * - `poses.txt`: the frames' camera-to-map poses (TUM format, see writeTUMPoses());
 * - `scene_mesh.ply`: all meshes, colored (SimulatedScene::toPolygonMesh());
 * - `object-<id>.ply` per object, map frame;
 * - `ground_truth.json`: format "pcl_grasp_envelope/simulated_scene/1" (groundTruthJSON());
 * - with setWriteDepthImages(): `depth/frame-NNNNNN.depth.png` (millimetres) and
 *   `depth/frame-NNNNNN.pose.txt` per frame (the 7-Scenes layout FrameSequence reads).
 *
 * \code
 * pcl::SimulatedSceneWriter writer;
 * writer.setWriteDepthImages (true);
 * if (!writer.write (scene, "out/sim"))
 *   std::cerr << writer.getLastError () << "\n";
 * \endcode
 */
class SimulatedSceneWriter
{
public:
  /** \brief Also write the 7-Scenes depth PNGs and pose files (default off). */
  void setWriteDepthImages (bool on) { depth_images_ = on; }
  /** \brief Whether the depth PNGs are written (see setWriteDepthImages()). */
  bool getWriteDepthImages () const { return depth_images_; }

  /** \brief Writes \a scene into \a directory.
   * \param[in] scene the scene with its frames
   * \param[in] directory the output directory (created if needed; files in it are overwritten)
   * \return false, logged and in getLastError(), when the directory cannot be created or a file
   * cannot be written (files written before stay) */
  bool write (const SimulatedScene& scene, const std::string& directory);

  /** \brief Why the last write() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

  /** \brief The ground truth of \a scene as JSON text (format
   * "pcl_grasp_envelope/simulated_scene/1"): scene kind, seed, target id, support, intrinsics,
   * noise model, per object its id, kind, pose [x y z qx qy qz qw], size, footprint radius,
   * color, primitive and mesh file, per frame its index, timestamp, camera-to-map pose and,
   * where \a frame_files names one, its file. Lengths in metres, rounded to micrometres. */
  static std::string groundTruthJSON (const SimulatedScene& scene,
                                      const std::vector<std::string>& frame_files = {});

private:
  bool fail (const std::string& message);
  bool keepError (const std::string& message);

  bool depth_images_ = false;
  std::string last_error_;
};

/** \brief Writes \a scene into \a directory with a SimulatedSceneWriter (no depth PNGs).
 *
 * \param[in] scene the scene with its frames
 * \param[in] directory the output directory (created if needed)
 * \param[out] error receives the reason when not null (see SimulatedSceneWriter::write())
 * \return false on failure, logged with reportError()
 */
bool writeSimulatedScene (const SimulatedScene& scene, const std::string& directory,
                          std::string* error = nullptr);

} // namespace pcl
