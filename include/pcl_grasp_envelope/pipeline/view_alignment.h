#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Settings of ViewAlignment. */
struct ViewAlignmentParameters
{
  /** \brief Voxel size the views are downsampled to before registration, metres (default 0.01). */
  float voxel_size = 0.01f;
  /** \brief Maximum correspondence distances of the coarse-to-fine ICP rounds, metres, in
   * order (default 0.16, 0.08, 0.04, 0.02: the first round captures calibration errors of up to
   * about 10 cm, the last one keeps only pairs within two voxels). */
  std::vector<float> max_correspondence_distances{0.16f, 0.08f, 0.04f, 0.02f};
  /** \brief Point-to-plane ICP (pcl::IterativeClosestPointWithNormals, default) or
   * point-to-point (pcl::IterativeClosestPoint). */
  bool point_to_plane = true;
  /** \brief ICP iterations per round (default 30). */
  int iterations_per_round = 30;
  /** \brief Depth beyond which points are ignored, metres (default 3). */
  float max_depth = 3.f;
  /** \brief Fewest point pairs within the last correspondence distance for an alignment to
   * count (default 200). */
  std::size_t min_correspondences = 200;
  /** \brief Smallest share of a view's downsampled points that must find a partner within the
   * last correspondence distance (default 0.2: opposite cameras share the floor and the
   * objects, not what lies behind them). */
  float min_overlap = 0.2f;
  /** \brief Largest RMS distance of those pairs, metres (default 0.01). */
  float max_rms = 0.01f;
  /** \brief Largest correction accepted: translation, metres (default 0.3), and rotation,
   * radians (default 0.35, about 20°); larger ones mean ICP slid into a wrong minimum. */
  float max_translation = 0.3f;
  float max_rotation = 0.35f; ///< see max_translation
};

/** \brief The outcome for one view (see ViewAlignment::compute()). */
struct ViewAlignmentResidual
{
  /** \brief Map-frame correction: the view's corrected camera-to-map pose is correction times
   * its given pose (identity for the reference view). */
  Eigen::Isometry3f correction = Eigen::Isometry3f::Identity ();
  std::size_t points = 0;          ///< downsampled points of the view
  std::size_t correspondences = 0; ///< of those, within the last correspondence distance
  float overlap = 0.f;             ///< correspondences / points
  float rms = 0.f;                 ///< RMS distance of the correspondences, metres
  float median_before = 0.f;       ///< median nearest-neighbour distance to the reference, given poses, m
  float median_after = 0.f;        ///< the same after the correction, metres
  bool converged = false;          ///< the last ICP round reported convergence
};

/** \brief The outcome of ViewAlignment::compute(): one entry per view, in input order. */
struct ViewAlignmentResult
{
  std::vector<ViewAlignmentResidual> views; ///< views[0] is the reference (identity)
};

/** \brief Refines the extrinsics of a fixed multi-camera rig so that its views agree before
 * they are fused: each view after the first is registered to the views before it (their
 * union, map frame) with point-to-plane ICP (pcl::IterativeClosestPointWithNormals) on
 * voxel-downsampled points, in coarse-to-fine rounds of decreasing maximum correspondence
 * distance. The first view stays fixed; it defines the map frame.
 *
 * Calibration of separate cameras commonly disagrees by centimetres, which fuses every
 * surface twice. An alignment that cannot be trusted is refused rather than applied: too few
 * pairs, too little overlap, an RMS residual above the limit, or a correction larger than the
 * limits all make compute() fail, naming the view and the figures.
 *
 * \code
 * pcl::ViewAlignment alignment;
 * alignment.addView (frame0.cloud, frame0.camera_to_map);
 * alignment.addView (frame1.cloud, frame1.camera_to_map);
 * pcl::ViewAlignmentResult result;
 * if (alignment.compute (result))
 *   pose1 = result.views[1].correction * frame1.camera_to_map;
 * \endcode
 */
class ViewAlignment
{
public:
  using Ptr = std::shared_ptr<ViewAlignment>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const ViewAlignment>; ///< shared pointer to const
  using Cloud = pcl::PointCloud<pcl::PointXYZRGBL>;      ///< a view's cloud (camera optical frame)
  using Parameters = ViewAlignmentParameters;            ///< the settings

  /** \brief An alignment with the default settings and no views. */
  ViewAlignment () = default;

  /** \brief The settings of the next compute(). */
  void setParameters (const Parameters& parameters) { parameters_ = parameters; }
  /** \brief The settings of the next compute(). */
  const Parameters& getParameters () const { return parameters_; }

  /** \brief Adds a view: its cloud in the camera optical frame (metres, NaN: no measurement)
   * and its camera-to-map pose. The first view added is the reference. */
  void addView (const Cloud::ConstPtr& cloud, const Eigen::Isometry3f& camera_to_map);
  /** \brief Removes all views. */
  void clearViews () { views_.clear (); }
  /** \brief Number of views added. */
  std::size_t numViews () const { return views_.size (); }

  /** \brief Registers every view after the first to the ones before it.
   * \param[out] result one residual per view (the reference's is the identity)
   * \return false with getLastError() when there are fewer than two views, a cloud is empty or
   * a pose is not rigid, the settings are invalid, or a view's alignment is refused (too few
   * correspondences, too little overlap, RMS too large, correction too large). result then
   * holds what was measured up to that view. */
  bool compute (ViewAlignmentResult& result);

  /** \brief Why the last compute() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

private:
  struct View
  {
    Cloud::ConstPtr cloud;
    Eigen::Isometry3f camera_to_map;
  };

  bool fail (const std::string& message);

  Parameters parameters_;
  std::vector<View> views_;
  std::string last_error_;
};

} // namespace pcl
