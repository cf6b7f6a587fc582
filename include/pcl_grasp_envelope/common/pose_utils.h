#pragma once

#include <Eigen/Geometry>

#include <array>
#include <string>

namespace pcl
{

/** \brief True when \a transform is rigid: the top-left 3 × 3 block is a rotation
 * (orthonormal and det +1, within \a tolerance), the bottom row is [0 0 0 1] and all entries
 * are finite.
 *
 * A check, not an operation: false is an answer and nothing is logged; the caller that then
 * refuses the transform reports it (docs/architecture.md, "Errors").
 *
 * \param[in] transform the matrix to check
 * \param[in] tolerance largest accepted deviation of |RᵀR − I|, |det R − 1| and the bottom row
 * \param[out] error receives what is wrong when not null (e.g. "the rotation is not
 * orthonormal (max |RᵀR − I| = 0.2)")
 */
bool isRigidTransform (const Eigen::Matrix4f& transform, float tolerance = 1e-3f,
                       std::string* error = nullptr);

/** \copydoc isRigidTransform(const Eigen::Matrix4f&, float, std::string*) */
bool isRigidTransform (const Eigen::Isometry3f& transform, float tolerance = 1e-3f,
                       std::string* error = nullptr);

/** \brief Pose as [x, y, z, qx, qy, qz, qw] (translation in metres, unit quaternion with
 * qw ≥ 0): the order of the envelope JSON and of TUM pose files. */
std::array<float, 7> poseToVector (const Eigen::Isometry3f& pose);

/** \brief Pose from [x, y, z, qx, qy, qz, qw] (the order of poseToVector()); the quaternion
 * is normalized. A check like isRigidTransform(): nothing is logged.
 *
 * \param[in] v translation (metres) and quaternion
 * \param[out] pose the pose; unchanged on failure
 * \param[out] error receives the reason when not null: an entry is not finite, or the
 * quaternion's norm lies outside [0.9, 1.1] (zero included)
 * \return true on success
 */
bool poseFromVector (const std::array<float, 7>& v, Eigen::Isometry3f& pose, std::string* error = nullptr);

} // namespace pcl
