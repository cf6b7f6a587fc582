#include <pcl_grasp_envelope/common/pose_utils.h>

#include <cmath>
#include <sstream>

bool
pcl::isRigidTransform (const Eigen::Matrix4f& t, float tolerance, std::string* error)
{
  std::ostringstream reason;
  if (!t.allFinite ())
    reason << "the transform has non-finite entries";
  else if (!t.row (3).isApprox (Eigen::RowVector4f (0, 0, 0, 1), tolerance)
           && (t.row (3) - Eigen::RowVector4f (0, 0, 0, 1)).norm () > tolerance)
    reason << "the bottom row is not [0 0 0 1]";
  else
  {
    const Eigen::Matrix3f r = t.topLeftCorner<3, 3> ();
    const float orth_error = (r.transpose () * r - Eigen::Matrix3f::Identity ()).cwiseAbs ().maxCoeff ();
    const float det = r.determinant ();
    if (orth_error > tolerance)
      reason << "the rotation is not orthonormal (max |RᵀR − I| = " << orth_error << ")";
    else if (std::abs (det - 1.f) > tolerance)
      reason << "the rotation is a reflection or scaled (det " << det << ")";
  }
  if (reason.tellp () == 0)
    return true;
  if (error)
    *error = reason.str ();
  return false;
}

bool
pcl::isRigidTransform (const Eigen::Isometry3f& t, float tolerance, std::string* error)
{
  return isRigidTransform (t.matrix (), tolerance, error);
}

std::array<float, 7>
pcl::poseToVector (const Eigen::Isometry3f& pose)
{
  Eigen::Quaternionf q (pose.linear ());
  q.normalize ();
  if (q.w () < 0.f)
    q.coeffs () = -q.coeffs ();
  const Eigen::Vector3f p = pose.translation ();
  return {p.x (), p.y (), p.z (), q.x (), q.y (), q.z (), q.w ()};
}

bool
pcl::poseFromVector (const std::array<float, 7>& v, Eigen::Isometry3f& pose, std::string* error)
{
  for (float x : v)
    if (!std::isfinite (x))
    {
      if (error)
        *error = "the pose has a non-finite entry";
      return false;
    }
  Eigen::Quaternionf q (v[6], v[3], v[4], v[5]);
  const float n = q.norm ();
  if (!(n >= 0.9f && n <= 1.1f))
  {
    if (error)
      *error = "the quaternion [qx qy qz qw] has norm " + std::to_string (n) + ", not 1";
    return false;
  }
  q.normalize ();
  pose = Eigen::Isometry3f::Identity ();
  pose.linear () = q.toRotationMatrix ();
  pose.translation () = Eigen::Vector3f (v[0], v[1], v[2]);
  return true;
}
