#pragma once
// The pipeline's depth views (private to the pipeline module): the fused frames kept as depth
// images, and the DepthViewOccupancySource built from them for the target.

#include <pcl_grasp_envelope/envelope/depth_view_occupancy_source.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>

#include <pcl/PolygonMesh.h>

#include <string>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** The fused frames kept as depth views, at most \a max of them: an even spread of the sequence
 * (every stride-th fused frame, the stride doubling whenever the views would exceed \a max). */
class DepthViewKeeper
{
public:
  explicit DepthViewKeeper (std::size_t max) : max_ (max == 0 ? 1 : max) {}
  /** Offers fused frame \a frame at \a camera_to_map; \a labels: keep its per-pixel labels. */
  void offer (const SensorFrame& frame, const Eigen::Isometry3f& camera_to_map, bool labels);
  const std::vector<DepthView>& views () const { return views_; }

private:
  std::size_t max_, stride_ = 1, offered_ = 0;
  std::vector<DepthView> views_;
  std::vector<std::size_t> order_; // fused-frame number of each view
};

/** What the depth-view occupancy of a target needs from the pipeline. */
struct DepthViewScene
{
  const std::vector<DepthView>& views;
  const std::vector<PipelineObject>& objects;
  const PipelineObject& target;
  const pcl::PolygonMesh* mesh;  ///< the fused scene colored by object (vertex labels), or null
  Eigen::Vector4f support_plane; ///< zero when unknown
  const TargetPrimitive* solid;  ///< the target's fitted primitive, or null
};

/** Builds and prepares the depth-view occupancy of \a scene for the region \a region at
 * \a resolution (fine cells \a subdivision times smaller). False with \a error on failure. */
bool makeDepthViewOccupancy (const DepthViewScene& scene, const DepthViewOccupancyParameters& parameters,
                             const Eigen::AlignedBox3f& region, float resolution, int subdivision,
                             DepthViewOccupancySource::Ptr& occupancy, std::string& error);

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
