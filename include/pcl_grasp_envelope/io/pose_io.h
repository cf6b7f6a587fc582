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
  double timestamp = 0.0;
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
};

/** \brief Reads a TUM RGB-D trajectory file: one pose per line, `timestamp tx ty tz qx qy qz qw`
 * (camera-to-map, metres), `#` starts a comment, blank lines are skipped.
 *
 * \return false with a reason naming the file and line in \a why when the file cannot be
 * read, a line does not hold exactly 8 numbers, or a quaternion is not of unit norm
 * (within [0.9, 1.1]; it is normalized otherwise).
 */
bool readTUMPoses (const std::string& path, std::vector<StampedPose>& poses, std::string* why = nullptr);

/** \brief Writes poses in the TUM format read by readTUMPoses() (with a `#` header line);
 * quaternions with qw ≥ 0. \return false with a reason in \a why when a pose is not rigid or
 * the file cannot be written. */
bool writeTUMPoses (const std::string& path, const std::vector<StampedPose>& poses,
                    std::string* why = nullptr);

/** \brief Reads a 4 × 4 row-major homogeneous camera-to-map matrix (metres) from a text file
 * (the 7-Scenes `frame-N.pose.txt` layout: four lines of four numbers).
 *
 * \return false with a reason naming the file (and line) in \a why when the file is missing,
 * does not hold exactly 16 numbers in 4 rows, or the matrix is not rigid
 * (pcl::isRigidTransform with \a tolerance).
 */
bool readPoseMatrixFile (const std::string& path, Eigen::Isometry3f& camera_to_map,
                         std::string* why = nullptr, float tolerance = 1e-3f);

/** \brief Writes a pose as a 4 × 4 row-major matrix, the layout readPoseMatrixFile() reads. */
bool writePoseMatrixFile (const std::string& path, const Eigen::Isometry3f& camera_to_map,
                          std::string* why = nullptr);

} // namespace pcl
