#include <pcl_grasp_envelope/simulation/depth_noise_model.h>

#include <pcl/exceptions.h>

#include <cmath>

float
pcl::DepthNoiseModel::axialSigma (float z, float theta)
{
  const float half_pi = 0.5f * static_cast<float> (M_PI);
  // Nguyen et al. 2012, fitted for 10° < θ < 60° and z up to 3 m; the angular term grows without
  // bound towards 90°, where dropouts take over.
  const float t = std::min (std::abs (theta), half_pi - 0.05f);
  return 0.0012f + 0.0019f * (z - 0.4f) * (z - 0.4f)
         + 0.0001f / std::sqrt (std::max (z, 1e-3f)) * t * t / ((half_pi - t) * (half_pi - t));
}

float
pcl::DepthNoiseModel::quantizationStep (float z, float fx) const
{
  return z * z / (static_cast<float> (subpixel_steps) * baseline * fx);
}

float
pcl::DepthNoiseModel::quantizeDepth (float z, float fx) const
{
  const float bf = baseline * fx * static_cast<float> (subpixel_steps); // z · disparity steps
  const float steps = std::round (bf / z);
  return steps >= 1.f ? bf / steps : std::numeric_limits<float>::quiet_NaN ();
}

void
pcl::DepthNoiseModel::apply (const CameraIntrinsics& k, const std::vector<float>& depth,
                             const std::vector<float>& incidence, std::mt19937_64& rng,
                             std::vector<float>& noisy) const
{
  const std::size_t n = static_cast<std::size_t> (k.width) * k.height;
  if (depth.size () != n || (!incidence.empty () && incidence.size () != n))
    throw pcl::BadArgumentException (
      "DepthNoiseModel::apply: the depth image (" + std::to_string (depth.size ())
        + " pixels) does not match the intrinsics (" + std::to_string (n) + ")",
      __FILE__, __func__, __LINE__);
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  std::uniform_real_distribution<float> uniform (0.f, 1.f);
  std::normal_distribution<float> gauss (0.f, 1.f);
  noisy.assign (n, nan);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t> (v) * k.width + u;
      const float z = depth[i];
      // Draw the same number of variates for every pixel, so one pixel's fate does not shift
      // the random stream of all later pixels (stable under small scene changes).
      const float r_edge = uniform (rng), r_drop = uniform (rng), g = gauss (rng);
      if (!std::isfinite (z) || z < min_range || z > max_range)
        continue;
      const float theta = incidence.empty () ? 0.f : incidence[i];
      if (theta > max_incidence_angle || r_drop < random_dropout)
        continue;
      bool edge = false;
      const int du[4] = {-1, 1, 0, 0}, dv[4] = {0, 0, -1, 1};
      for (int j = 0; j < 4 && !edge; ++j)
      {
        const int uu = u + du[j], vv = v + dv[j];
        if (uu < 0 || vv < 0 || uu >= k.width || vv >= k.height)
          continue;
        const float zn = depth[static_cast<std::size_t> (vv) * k.width + uu];
        edge = !std::isfinite (zn) || std::abs (zn - z) > edge_threshold_rel * z;
      }
      if (edge && r_edge < edge_dropout)
        continue;
      float zn = axial_noise ? z + axialSigma (z, theta) * g : z;
      if (quantize)
        zn = quantizeDepth (zn, k.fx);
      if (std::isfinite (zn) && zn > 0.f)
        noisy[i] = zn;
    }
}
