#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace pcl
{

/** \brief Depth noise of a PrimeSense structured-light sensor (Asus Xtion, Kinect v1), applied to
 * a clean rendered depth image.
 *
 * Model, in this order, per pixel:
 *  1. range limits: depths outside [min_range, max_range] (metres) give no measurement;
 *  2. dropouts: pixels at depth edges (a 4-neighbour differs by more than
 *     edge_threshold_rel · z, or has no depth) are dropped with probability edge_dropout,
 *     pixels seen at grazing angles (angle between ray and surface normal above
 *     max_incidence_angle) always, and any pixel with probability random_dropout;
 *  3. axial noise: Gaussian with the standard deviation of Nguyen, Izadi & Lovell
 *     ("Modeling Kinect sensor noise for improved 3D reconstruction and tracking", 3DIMPVT
 *     2012), σ_z(z, θ) = 0.0012 + 0.0019 (z − 0.4)² + 0.0001 / √z · θ² / (π/2 − θ)² metres,
 *     θ the angle between ray and surface normal;
 *  4. disparity quantization: the sensor measures disparity in 1/subpixel_steps pixel steps,
 *     d = baseline · fx / z; the depth is snapped to the nearest step, so the depth
 *     resolution is z² / (subpixel_steps · baseline · fx) (≈ 3 mm at 1 m for fx = 525).
 * Lateral noise is not modelled. The result depends only on the inputs and the generator.
 */
struct DepthNoiseModel
{
  float min_range = 0.5f;              ///< metres
  float max_range = 3.5f;              ///< metres
  float baseline = 0.075f;             ///< projector–camera baseline, metres
  int subpixel_steps = 8;              ///< disparity steps per pixel
  float edge_threshold_rel = 0.03f;    ///< depth jump (fraction of z) that makes an edge
  float edge_dropout = 0.5f;           ///< probability of dropping an edge pixel
  float max_incidence_angle = 1.3963f; ///< radians (80°): steeper surfaces return nothing
  float random_dropout = 0.002f;       ///< probability of dropping any pixel
  bool axial_noise = true;             ///< add the Gaussian axial noise
  bool quantize = true;                ///< snap to disparity steps

  /** \brief σ_z in metres of the axial noise at depth \a z (metres), incidence \a theta (radians). */
  static float axialSigma (float z, float theta = 0.f);

  /** \brief Depth resolution (one disparity step) at depth \a z for focal length \a fx, metres. */
  float quantizationStep (float z, float fx) const;

  /** \brief The depth closest to \a z on the disparity grid of focal length \a fx. */
  float quantizeDepth (float z, float fx) const;

  /** \brief Applies the model to a row-major depth image (metres, NaN = no hit) of the size of
   * \a intrinsics; \a incidence holds θ per pixel (radians; empty: 0 everywhere). Pixels that
   * give no measurement become NaN. */
  void apply (const CameraIntrinsics& intrinsics, const std::vector<float>& depth,
              const std::vector<float>& incidence, std::mt19937_64& rng, std::vector<float>& noisy) const;
};

} // namespace pcl
