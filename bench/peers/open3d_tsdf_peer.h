// Open3D's TSDF volumes as benchmark peers, behind an interface free of Open3D and PCL types
// (their Eigen/fmt headers clash when both are included in one translation unit).
#pragma once

#include <cstdint>
#include <memory>

namespace pcl_ge_bench
{

/** \brief One Open3D 0.16 TSDF volume (pipelines::integration), no color. */
class Open3DTSDFPeer
{
public:
  /** \brief ScalableTSDFVolume (16³ volume units, depth sampling stride 4: Open3D's defaults). */
  static std::unique_ptr<Open3DTSDFPeer> scalable (double voxel, double truncation);

  /** \brief UniformTSDFVolume: a cube of \a resolution³ voxels with its lowest corner at \a origin. */
  static std::unique_ptr<Open3DTSDFPeer> uniform (double voxel, double truncation, int resolution,
                                                  const double origin[3]);

  virtual ~Open3DTSDFPeer () = default;

  /** \brief Prepares a 16-bit depth image (row-major, \a depth_scale units per metre) as an
   * Open3D RGBD image, depths beyond \a max_depth dropped (not timed by the benchmark). */
  virtual void setFrame (const std::uint16_t* depth, int width, int height, double depth_scale,
                         double max_depth)
    = 0;

  /** \brief Integrates the prepared frame. \a camera_to_map: 4 × 4 column-major (Eigen layout). */
  virtual void integrate (double fx, double fy, double cx, double cy, const float camera_to_map[16]) = 0;

  virtual void reset () = 0;

  /** \brief Vertices of the extracted triangle mesh. */
  virtual std::size_t meshVertices () = 0;
};

} // namespace pcl_ge_bench
