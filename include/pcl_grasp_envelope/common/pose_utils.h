#pragma once

#include <Eigen/Geometry>

#include <array>
#include <string>

namespace pcl
{

/** \brief True when the top-left 3 × 3 block is a rotation (orthonormal, det +1, within
 * \a tolerance), the bottom row is [0 0 0 1] and all entries are finite; otherwise false
 * with the reason in \a why (if given). */
bool isRigidTransform (const Eigen::Matrix4f& transform, float tolerance = 1e-3f, std::string* why = nullptr);

/** \copydoc isRigidTransform(const Eigen::Matrix4f&, float, std::string*) */
bool isRigidTransform (const Eigen::Isometry3f& transform, float tolerance = 1e-3f,
                       std::string* why = nullptr);

/** \brief Pose as [x, y, z, qx, qy, qz, qw] (the files' convention; qw ≥ 0). */
std::array<float, 7> poseToVector (const Eigen::Isometry3f& pose);

/** \brief Pose from [x, y, z, qx, qy, qz, qw]; the quaternion is normalized. Returns false
 * (reason in \a why) when an entry is not finite or the quaternion norm is far from 1
 * (outside [0.9, 1.1]) or zero. */
bool poseFromVector (const std::array<float, 7>& v, Eigen::Isometry3f& pose, std::string* why = nullptr);

} // namespace pcl
