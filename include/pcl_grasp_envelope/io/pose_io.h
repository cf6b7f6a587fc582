#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace pcl
{

/** \brief A camera pose with its time: camera-to-map (the camera optical frame, z forward,
 * expressed in the map frame), metres; timestamp in seconds. */
struct StampedPose
{
  double timestamp = 0.0; ///< seconds
  /** \brief Camera optical frame → map frame, metres. */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
};

/** \brief Reads a TUM RGB-D trajectory file: one pose per line, `timestamp tx ty tz qx qy qz qw`
 * (camera-to-map, metres), `#` starts a comment, blank lines are skipped.
 *
 * \param[in] path the trajectory file
 * \param[out] poses the poses in file order (cleared first)
 * \param[out] error receives the reason, naming the file and line, when not null: the file
 * cannot be read, a line does not hold exactly 8 numbers, or a quaternion is not of unit norm
 * (within [0.9, 1.1]; it is normalized otherwise)
 * \return false on failure, logged with reportError()
 */
bool readTUMPoses (const std::string& path, std::vector<StampedPose>& poses, std::string* error = nullptr);

/** \brief Writes poses in the TUM format read by readTUMPoses() (with a `#` header line);
 * quaternions with qw ≥ 0.
 *
 * \param[in] path the file to create or overwrite
 * \param[in] poses camera-to-map poses with their timestamps
 * \param[out] error receives the reason when not null: a pose is not rigid or the file cannot
 * be written
 * \return false on failure, logged with reportError()
 */
bool writeTUMPoses (const std::string& path, const std::vector<StampedPose>& poses,
                    std::string* error = nullptr);

/** \brief Reads a 4 × 4 row-major homogeneous camera-to-map matrix (metres) from a text file
 * (the 7-Scenes `frame-N.pose.txt` layout: four lines of four numbers), accepting it when it is
 * rigid within 1e-3 (pcl::isRigidTransform).
 *
 * \param[in] path the pose file
 * \param[out] camera_to_map the pose; unchanged on failure
 * \param[out] error receives the reason, naming the file (and line), when not null: the file
 * is missing, does not hold exactly 16 numbers in 4 rows, or the matrix is not rigid
 * \return false on failure, logged with reportError()
 */
bool readPoseMatrixFile (const std::string& path, Eigen::Isometry3f& camera_to_map,
                         std::string* error = nullptr);

/** \brief readPoseMatrixFile() with the rigidity tolerance \a tolerance (see
 * pcl::isRigidTransform) instead of 1e-3.
 *
 * \param[in] path the pose file
 * \param[out] camera_to_map the pose; unchanged on failure
 * \param[in] tolerance largest accepted deviation from a rigid transform
 * \param[out] error receives the reason when not null (see the other overload)
 * \return false on failure, logged with reportError()
 */
bool readPoseMatrixFile (const std::string& path, Eigen::Isometry3f& camera_to_map, float tolerance,
                         std::string* error = nullptr);

/** \brief Writes a pose as a 4 × 4 row-major matrix, the layout readPoseMatrixFile() reads.
 *
 * \param[in] path the file to create or overwrite
 * \param[in] camera_to_map the pose (must be rigid), metres
 * \param[out] error receives the reason when not null: the pose is not rigid or the file
 * cannot be written
 * \return false on failure, logged with reportError()
 */
bool writePoseMatrixFile (const std::string& path, const Eigen::Isometry3f& camera_to_map,
                          std::string* error = nullptr);

} // namespace pcl
