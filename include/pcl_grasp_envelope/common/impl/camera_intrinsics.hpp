#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <cmath>

template <typename PointT>
bool
pcl::estimateIntrinsicsFromOrganizedCloud (const pcl::PointCloud<PointT>& cloud, CameraIntrinsics& intrinsics,
                                           std::string* error, float* rms_residual_px)
{
  auto fail = [error] (const std::string& reason)
  {
    if (error)
      *error = reason;
    return false;
  };
  if (cloud.empty ())
    return fail ("the cloud is empty");
  if (!cloud.isOrganized () || cloud.height < 2)
    return fail ("the cloud is not organized (height " + std::to_string (cloud.height) + ")");

  // Two independent 1-D linear fits: u = fx·(x/z) + cx and v = fy·(y/z) + cy.
  double su = 0, sa = 0, saa = 0, sau = 0, sv = 0, sb = 0, sbb = 0, sbv = 0;
  std::size_t n = 0;
  for (std::uint32_t v = 0; v < cloud.height; ++v)
    for (std::uint32_t u = 0; u < cloud.width; ++u)
    {
      const PointT& p = cloud (u, v);
      if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z) || !(p.z > 0.f))
        continue;
      const double a = p.x / p.z, b = p.y / p.z;
      su += u;
      sa += a;
      saa += a * a;
      sau += a * u;
      sv += v;
      sb += b;
      sbb += b * b;
      sbv += b * v;
      ++n;
    }
  if (n < 16)
    return fail ("too few finite points with positive depth (" + std::to_string (n) + ")");
  const double dn = static_cast<double> (n);
  const double var_a = saa - sa * sa / dn, var_b = sbb - sb * sb / dn;
  if (var_a <= 1e-12 * dn || var_b <= 1e-12 * dn)
    return fail ("the finite points do not span the image (degenerate fit)");
  const double fx = (sau - sa * su / dn) / var_a;
  const double cx = (su - fx * sa) / dn;
  const double fy = (sbv - sb * sv / dn) / var_b;
  const double cy = (sv - fy * sb) / dn;
  if (!(fx > 0) || !(fy > 0))
    return fail ("the fit gives non-positive focal lengths (is the cloud in a camera frame?)");

  if (rms_residual_px)
  {
    double sq = 0;
    for (std::uint32_t v = 0; v < cloud.height; ++v)
      for (std::uint32_t u = 0; u < cloud.width; ++u)
      {
        const PointT& p = cloud (u, v);
        if (!std::isfinite (p.x) || !std::isfinite (p.y) || !std::isfinite (p.z) || !(p.z > 0.f))
          continue;
        const double du = fx * p.x / p.z + cx - u, dv = fy * p.y / p.z + cy - v;
        sq += du * du + dv * dv;
      }
    *rms_residual_px = static_cast<float> (std::sqrt (sq / dn));
  }
  intrinsics = CameraIntrinsics (static_cast<float> (fx), static_cast<float> (fy), static_cast<float> (cx),
                                 static_cast<float> (cy), static_cast<int> (cloud.width),
                                 static_cast<int> (cloud.height));
  return true;
}
