#pragma once

#include <string>

namespace pcl
{

/** \brief Axial depth noise σ(z) of an RGB-D sensor: how far a measured depth may lie from the
 * surface, the unit in which the occupancy sources decide that a ray "clearly" passed a point
 * (docs/architecture.md, "Unknown space").
 *
 * Models:
 * - STRUCTURED_LIGHT (PrimeSense: Asus Xtion, Kinect v1): σ = 0.0012 + 0.0019 (z − 0.4)² metres,
 *   the fit of Nguyen, Izadi and Lovell ("Modeling Kinect sensor noise for improved 3D
 *   reconstruction and tracking", 3DIMPVT 2012) for surfaces facing the sensor within 60°;
 *   about 1.5 mm at 0.8 m and 3.9 mm at 1.6 m.
 * - ACTIVE_STEREO (Intel RealSense D400): σ = z² · subpixel / (fx · baseline), Intel's RMS depth
 *   error formula, with the subpixel accuracy 0.08 px and the 50 mm baseline of the D415/D435;
 *   about 1.6 mm at 1 m for fx = 640 px.
 * - CONSTANT: σ = constant_sigma at every depth (synthetic or pre-filtered depth).
 */
struct DepthSensorNoise
{
  /** \brief The noise model. */
  enum class Model
  {
    STRUCTURED_LIGHT, ///< PrimeSense (Xtion, Kinect v1)
    ACTIVE_STEREO,    ///< RealSense D400
    CONSTANT          ///< constant_sigma everywhere
  };

  Model model = Model::STRUCTURED_LIGHT; ///< the model
  float subpixel = 0.08f;                ///< ACTIVE_STEREO: disparity accuracy, pixels
  float baseline = 0.05f;                ///< ACTIVE_STEREO: stereo baseline, metres
  float constant_sigma = 0.002f;         ///< CONSTANT: σ, metres

  /** \brief σ in metres at depth \a z (metres) for a camera of focal length \a fx (pixels; only
   * ACTIVE_STEREO uses it). */
  float sigma (float z, float fx) const;

  /** \brief Parses "structured_light", "active_stereo" or "constant"; false otherwise. */
  static bool parseModel (const std::string& name, Model& model);
};

} // namespace pcl
