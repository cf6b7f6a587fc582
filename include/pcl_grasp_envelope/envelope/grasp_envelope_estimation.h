#pragma once

#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/common/primitive_shape.h>
#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_diagnosis.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/grasp_sample_state.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <pcl/PointIndices.h>
#include <pcl/pcl_base.h>
#include <pcl/point_cloud.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace pcl
{

namespace grasp_envelope
{
namespace detail
{

/** \brief Counters of one collision pass. */
struct CollisionPassStats
{
  std::size_t cells = 0;               ///< scene cells received
  std::size_t cells_in_reach = 0;      ///< cells inside the map's reach cylinder
  std::size_t target_cells = 0;        ///< of those, holding target
  std::size_t runs_visited = 0;        ///< palm + finger runs applied by the broad phase
  std::size_t unknown_cells = 0;       ///< of those, unknown
  std::size_t exact_candidates = 0;    ///< samples with grown contact, tested exactly (narrow phase)
  std::size_t exact_cells = 0;         ///< cells whose footprints list such a sample
  std::size_t sub_cells = 0;           ///< finer cells those cells hold (OccupancySource::getSubCells())
  std::size_t exact_box_tests = 0;     ///< (sample, cube) palm and finger tests of the narrow phase
  std::size_t palm_freed = 0;          ///< candidates whose grown palm collides but whose exact palm is free
  std::size_t target_points = 0;       ///< target surface points given for the exact contact test
  std::size_t exact_contact_tests = 0; ///< (sample, point) finger tests of the exact contact check
  std::size_t contacts_rejected = 0;   ///< samples whose grown contact the exact test rejected
};

/** \brief What unknown space is for the collision pass, and how deep contact must be. */
struct CollisionPassPolicy
{
  bool palm_unknown_occupied = true;    ///< unknown cells hit the palm
  bool fingers_unknown_occupied = true; ///< unknown cells stop the fingers
  float contact_inset = 0.f;            ///< metres a target point must lie inside a finger box for contact
};

/** \brief The finer cells some scene cells hold (OccupancySource::getSubCells()), for the
 * narrow phase: cells [begin[i], begin[i + 1]) of \a cells lie in the i-th requested scene
 * cell, indices of the grid `subdivision` times finer; a requested cell without any is tested as
 * its own cube. */
struct SubCells
{
  int subdivision = 1;              ///< fine cells per scene cell edge
  std::vector<std::uint32_t> begin; ///< one more than the cells requested
  std::vector<FlaggedCell> cells;   ///< fine cells (CellFlags)
};

/** \brief Fills \a out with the finer cells of the scene cells whose indices (into the pass's
 * cell list) are given; may leave \a out empty (no detail). */
using SubCellProvider = std::function<void (const std::vector<std::size_t>& cells, SubCells& out)>;

/** \brief The collision pass of paper Sec. III-C on flagged cells (map-aligned grid of the
 * map's resolution): palm hits, finger opening bounds and contact per sample, into \a states
 * (one per sample of the map's primitive, linear-index order; docs/architecture.md,
 * "Collision rules").
 *
 * A broad phase through the map's grown footprints finds, per sample, the cells it may touch
 * (target cells first; runs of samples without grown contact are then skipped, so the states of
 * such invalid samples may be partial). A narrow phase then tests every sample with grown
 * contact exactly against those cells: the palm box against each cell's cube (or the finer cells
 * \a sub_cells gives for it) by separating axes, the fingers against each cube's circumscribed
 * sphere. Contact is certified against \a target_points: a sample that would be valid (with
 * unknown space free) keeps its contact only when a finger box, shrunk by the policy's contact
 * inset on every face, sweeps one of them; no points, no contact.
 * \param[in] map the collision map
 * \param[in] primitive_in_map pose of the primitive in the map frame
 * \param[in] cells the scene cells (map-aligned grid of the map's resolution)
 * \param[in] target_points the target's observed surface points, map frame
 * \param[in] policy unknown space and the contact inset
 * \param[in] sub_cells the finer structure of cells (may be empty: cells are their own cubes)
 * \param[out] states one state per sample
 * \param[out] stats counters of the pass (if given)
 * \param[out] blocking_unknown indices into \a cells of the unknown cells that block a sample
 * which would be valid if unknown space were free (if given) */
void collisionPass (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map,
                    const std::vector<FlaggedCell>& cells, const std::vector<Eigen::Vector3f>& target_points,
                    const CollisionPassPolicy& policy, const SubCellProvider& sub_cells,
                    std::vector<GraspSampleState>& states, CollisionPassStats* stats = nullptr,
                    std::vector<std::size_t>* blocking_unknown = nullptr);

/** \brief The approach check (GraspEnvelopeEstimation::setCheckApproach()) on the states of
 * collisionPass(): every sample that is valid there is marked GraspSampleState::approach_blocked
 * when a cell lies in its swept palm (occupied, or unknown with \a palm_unknown_occupied), or when
 * the swept fingers' opening bounds (a target cell raises q_min, an obstacle cell — or an unknown
 * cell with \a fingers_unknown_occupied — lowers q_max, as in the final posture) leave no opening
 * in its interval; otherwise its interval shrinks to what the approach allows. The map must have
 * approach footprints (CollisionMap::hasApproach()).
 * \param[in] map the collision map
 * \param[in] primitive_in_map pose of the primitive in the map frame
 * \param[in] cells the scene cells, as given to collisionPass()
 * \param[in] palm_unknown_occupied unknown cells hit the swept palm
 * \param[in] fingers_unknown_occupied unknown cells stop the swept fingers
 * \param[in,out] states the states of collisionPass()
 * \return the number of samples whose approach is blocked */
std::size_t approachPass (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map,
                          const std::vector<FlaggedCell>& cells, bool palm_unknown_occupied,
                          bool fingers_unknown_occupied, std::vector<GraspSampleState>& states);

/** \brief Fine cells per scene-cell edge of the narrow phase at \a resolution: cells of about
 * 2.5 mm, 1 to 4 per edge (the narrow phase's cost grows with its cube). */
inline int
subCellSubdivision (float resolution)
{
  const int s = static_cast<int> (resolution / 0.0025f + 0.5f);
  return s < 1 ? 1 : (s > 4 ? 4 : s);
}

/** \brief Axis-aligned box (map frame) around the map's reach cylinder placed at
 * \a primitive_in_map. */
Eigen::AlignedBox3f reachRegion (const CollisionMap& map, const Eigen::Isometry3f& primitive_in_map);

} // namespace detail
} // namespace grasp_envelope

/** \brief Grasp envelope extraction (paper Sec. III-C and III-D): the online collision pass of
 * a primitive's samples against the scene, followed by the maximum-volume box search.
 *
 * Inputs, PCL style:
 * - the scene: either setInputCloud() (map frame, metres) with the target given by
 *   setTargetIndices() (also under the older name setIndices(); unlike PCL's setIndices() it
 *   names the target, not a subset to process) or setTargetLabel(), or setOccupancySource() (TSDF maps and
 * others; label the target with TargetMarkingOccupancySource when the source does not);
 * - setPrimitive() (sample grid and pose in the map frame) or setPrimitivePose();
 * - setCollisionMap() (built for the same gripper, grid and resolution) and optionally
 *   setGripper() (checked against the map; default: the map's gripper).
 *
 * Collision rules (docs/architecture.md, "Collision rules"): a scene cell in a palm footprint
 * invalidates the sample; a target cell under a finger swept at [a, b] raises q_min to b; any
 * other occupied cell under a finger lowers q_max to a; a sample has contact when a finger box
 * really sweeps a point of the target's observed surface (exact test,
 * OccupancySource::getTargetSurfacePoints()); a sample is valid when q_min < q_max and it has
 * contact. A point-cloud cell holding both target and other points applies both rules. Unknown
 * space is occupied for the palm and for the fingers by default (setUnknownPolicy). Optionally,
 * only samples whose approach axis lies in a cone around a direction are kept (Sec. IV-B,
 * setApproachCone). getDiagnosis() counts the samples each rule removed.
 *
 * Results and errors (docs/architecture.md, "Errors"): compute() returns false only for bad
 * input, with the message in getLastError(). An empty result is a success: compute() returns
 * true with no envelope, and getNoEnvelopeReason() says why (no occupied cell in reach, no
 * target cell in reach, no finger touches the target, every touching sample collides, no
 * valid sample in the approach cone, ...).
 *
 * \code
 * pcl::GraspEnvelopeEstimation<pcl::PointXYZL> estimation;
 * estimation.setInputCloud (scene);          // map frame
 * estimation.setTargetLabel (3);
 * estimation.setPrimitive (primitive);       // grid and pose in the map frame
 * estimation.setCollisionMap (map);          // shared, read only
 * std::vector<pcl::GraspEnvelope> envelopes;
 * if (!estimation.compute (envelopes))
 *   std::cerr << estimation.getLastError () << "\n";
 * else if (envelopes.empty ())
 *   std::cout << "no envelope: " << estimation.getNoEnvelopeReason () << "\n";
 * \endcode
 *
 * compute() is single-threaded; estimators are independent objects that may share one const
 * CollisionMap and run concurrently.
 *
 * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL and
 * pcl::PointXYZL (target labels need a type with a label field); other point types need
 * PCL_NO_PRECOMPILE.
 */
template <typename PointT> class GraspEnvelopeEstimation
{
public:
  using Ptr = std::shared_ptr<GraspEnvelopeEstimation<PointT>>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GraspEnvelopeEstimation<PointT>>; ///< shared pointer to const
  using PointCloud = pcl::PointCloud<PointT>;                              ///< the scene cloud type
  using PointCloudConstPtr = typename PointCloud::ConstPtr;                ///< shared scene cloud

  /** \brief Timings of the last compute(), milliseconds, and counters. */
  struct Timing
  {
    double voxelization_ms = 0.0; ///< scene cloud → cells (0 when cached or using a source)
    double cells_ms = 0.0;        ///< fetching the cells in reach from the source
    double collision_ms = 0.0;    ///< the collision pass (with the approach check, if on)
    double approach_ms = 0.0;     ///< of collision_ms: the approach check
    double box_search_ms = 0.0;   ///< maximum-volume boxes and envelope building
    double total_ms = 0.0;        ///< the whole compute()
    grasp_envelope::detail::CollisionPassStats pass; ///< counters of the collision pass
  };

  /** \brief An estimator without scene, primitive or map. */
  GraspEnvelopeEstimation () = default;

  /** \brief The scene cloud, map frame (NaN / Inf points are skipped). */
  void setInputCloud (const PointCloudConstPtr& cloud)
  {
    cloud_ = cloud;
    cloud_dirty_ = true;
  }

  /** \brief The scene cloud of setInputCloud() (null when none was set). */
  const PointCloudConstPtr& getInputCloud () const { return cloud_; }

  /** \brief Indices of the target's points in the input cloud (the object to grasp; the whole
   * cloud stays the scene). */
  void setTargetIndices (const std::vector<int>& indices)
  {
    target_indices_ = indices;
    use_label_ = false;
    has_target_ = true;
    cloud_dirty_ = true;
  }

  /** \brief setTargetIndices() from PCL's shared indices: a pcl::IndicesPtr / IndicesConstPtr or
   * a pcl::PointIndices::Ptr / ConstPtr (a segmentation result); a null pointer means no target
   * point. A template, so that a braced list of indices still picks the std::vector overload. */
  template <
    typename IndicesT,
    typename = std::enable_if_t<
      std::is_same_v<std::remove_const_t<IndicesT>,
                     pcl::Indices> || std::is_same_v<std::remove_const_t<IndicesT>, pcl::PointIndices>>>
  void setTargetIndices (const std::shared_ptr<IndicesT>& indices)
  {
    if (!indices)
      setTargetIndices (std::vector<int> ());
    else if constexpr (std::is_same_v<std::remove_const_t<IndicesT>, pcl::PointIndices>)
      setTargetIndices (std::vector<int> (indices->indices.begin (), indices->indices.end ()));
    else
      setTargetIndices (std::vector<int> (indices->begin (), indices->end ()));
  }

  /** \brief The target indices of setTargetIndices() (empty when the target is given by label). */
  const std::vector<int>& getTargetIndices () const { return target_indices_; }

  /** \brief The same as setTargetIndices(), kept for code written before it. Note the meaning:
   * unlike pcl::PCLBase::setIndices() (the subset of the cloud to process), here the indices
   * name the target; the whole input cloud is always the scene. */
  void setIndices (const std::vector<int>& indices) { setTargetIndices (indices); }

  /** \brief setTargetIndices() of PCL's shared indices (pcl::IndicesPtr, pcl::PointIndices::ConstPtr,
   * …), under the older name (see above). */
  template <
    typename IndicesT,
    typename = std::enable_if_t<
      std::is_same_v<std::remove_const_t<IndicesT>,
                     pcl::Indices> || std::is_same_v<std::remove_const_t<IndicesT>, pcl::PointIndices>>>
  void setIndices (const std::shared_ptr<IndicesT>& indices)
  {
    setTargetIndices (indices);
  }

  /** \brief Target points: those whose label field / \a divisor equals \a label (point
   * types with a label field; divisor 10 for the mOSD scheme where label / 10 is the object). */
  void setTargetLabel (std::uint32_t label, std::uint32_t divisor = 1)
  {
    target_label_ = label;
    label_divisor_ = divisor;
    use_label_ = true;
    has_target_ = true;
    cloud_dirty_ = true;
  }

  /** \brief Scene occupancy from another source (used instead of the input cloud when set). */
  void setOccupancySource (const OccupancySource::ConstPtr& source) { source_ = source; }

  /** \brief The primitive: sample grid and pose in the map frame. */
  void setPrimitive (const GraspEnvelopePrimitive& primitive)
  {
    primitive_ = primitive;
    has_primitive_ = true;
    has_pose_ = true;
  }

  /** \brief Pose of the primitive in the map frame (origin at the object centre, z along its
   * axis), keeping the grid of setPrimitive() or, without one, taking the collision map's grid at
   * compute(). False, logged and in getLastError(), when it is not a rigid transform; the previous
   * pose stays then. */
  bool setPrimitivePose (const Eigen::Isometry3f& pose);

  /** \brief The primitive (grid and pose, map frame). */
  const GraspEnvelopePrimitive& getPrimitive () const { return primitive_; }

  /** \brief The precomputed collision map (shared, read only). */
  void setCollisionMap (const CollisionMap::ConstPtr& map) { map_ = map; }

  /** \brief The gripper; must match the map's. */
  void setGripper (const GripperModel& gripper)
  {
    gripper_ = gripper;
    has_gripper_ = true;
  }

  /** \brief Whether never-observed space counts as occupied for the palm and for the fingers
   * (default true for both, the safe choice: a robot does not close its fingers into space it
   * has not seen). (false, false) is the optimistic rule. */
  void setUnknownPolicy (bool palm_unknown_occupied, bool fingers_unknown_occupied)
  {
    palm_unknown_occupied_ = palm_unknown_occupied;
    fingers_unknown_occupied_ = fingers_unknown_occupied;
  }

  /** \brief How deep (metres, ≥ 0) an observed target point must lie inside a finger box for
   * the sample to have contact (default kDefaultContactInset). A point that a finger only grazes
   * at its edge is often depth noise at the object's silhouette, not its surface; 0 accepts
   * any covered point. Returns false (and keeps the old value) for a negative or non-finite
   * inset; compute() fails when it reaches half the gripper's smallest finger dimension. */
  bool setContactInset (float inset);

  /** \brief The inset of setContactInset(). */
  float getContactInset () const { return contact_inset_; }

  /** \brief The default of setContactInset(), metres. */
  static constexpr float kDefaultContactInset = 0.003f;

  /** \brief Keep only samples whose approach axis (gripper z, map frame) makes an angle of at
   * most \a half_angle (rad, in (0, π], default π/4) with \a direction (Sec. IV-B). The same
   * half-angle as the `upper` bound of a CartesianConstraint::Type::APPROACH_CONE. Samples outside
   * are marked GraspSampleState::outside_cone in getSampleStates(). */
  void setApproachCone (const Eigen::Vector3f& direction, float half_angle = static_cast<float> (M_PI / 4.0))
  {
    cone_direction_ = direction;
    cone_half_angle_ = half_angle;
    use_cone_ = true;
  }

  /** \brief Also require the straight approach to be free (default false): a sample is valid only
   * when the palm and the fingers, opened to the pre-grasp opening and moved back along the
   * gripper's −z by the collision map's approach stand-off (CollisionMap::getApproachStandoff()),
   * meet no cell on the way in, under the same occupancy and unknown-space rules as the final
   * posture (docs/architecture.md, "Collision rules"). Needs a map built with approach
   * footprints (CollisionMapPrecompute::setApproachStandoff()); compute() fails otherwise. */
  void setCheckApproach (bool check) { check_approach_ = check; }

  /** \brief Whether setCheckApproach() is on. */
  bool getCheckApproach () const { return check_approach_; }

  /** \brief The cone of setApproachCone(): its half-angle, radians. */
  float getApproachConeHalfAngle () const { return cone_half_angle_; }

  /** \brief Viewpoint of the input cloud (sensor origin and orientation, map frame), for its
   * unknown space (PointCloudOccupancySource::setViewpoint()); default: the cloud's
   * sensor_origin_ / sensor_orientation_ under the rule documented there. */
  void setViewpoint (const Eigen::Vector3f& origin,
                     const Eigen::Quaternionf& orientation = Eigen::Quaternionf::Identity ())
  {
    viewpoint_origin_ = origin;
    viewpoint_orientation_ = orientation;
    has_viewpoint_ = true;
    cloud_dirty_ = true;
  }

  /** \brief The target's fitted solid (map frame; cylinder: z along the axis, \a height its
   * extent; sphere: \a height unused): unknown cells that may intersect it (centre within half a cell
   * diagonal of the solid) and that the scene places in the target's
   * own occlusion shadow (OccupancySource::getTargetShadow()) count as target cells: the palm must
   * avoid them and the fingers must enclose them, but they give no contact (only observed surface
   * does), under either unknown-space rule (with a shape the unknown cells are fetched even when
   * both rules treat unknown space as free). Without a shape (the default) such cells stay
   * unknown. */
  void setTargetShape (PrimitiveShape shape, const Eigen::Isometry3f& pose, float radius, float height)
  {
    shape_ = shape;
    shape_pose_ = pose;
    shape_radius_ = radius;
    shape_height_ = height;
    has_shape_ = true;
    cloud_dirty_ = true;
  }

  /** \brief No target shape (the default): unknown cells stay unknown. */
  void clearTargetShape () { has_shape_ = false; }

  /** \brief Keep samples of every approach direction again (no cone). */
  void clearApproachCone () { use_cone_ = false; }

  /** \brief At most this many disjoint envelopes (default 1). */
  void setMaxEnvelopes (std::size_t n) { max_envelopes_ = n; }

  /** \brief Runs the collision pass and the box search.
   * \param[out] envelopes ranked 0, 1, … (at most setMaxEnvelopes()), disjoint
   * \return false, logged and in getLastError(), on bad input: no map, a map for another
   * gripper / grid, no scene, no target, target indices out of range, a target label on a
   * type without labels, a non-rigid pose, a bad cone, an occupancy source that rejects the
   * query. An empty scene or a target that no sample touches is not an error: true with
   * \a envelopes empty and the explanation in getNoEnvelopeReason(). */
  bool compute (std::vector<GraspEnvelope>& envelopes);

  /** \brief Collision pass and cone filter (GraspSampleState::outside_cone), no box search: one
   * state per sample (linear-index order), also kept for getSampleStates(), getValidCount() and
   * getDiagnosis(). Same errors as compute(). */
  bool computeSampleStates (std::vector<GraspSampleState>& states);

  /** \brief Sample states of the last compute() or computeSampleStates(), with the cone filter
   * applied (valid() agrees with getValidCount()). */
  const std::vector<GraspSampleState>& getSampleStates () const { return states_; }

  /** \brief Per-rule counts of the last compute() or computeSampleStates() and the unknown cells
   * that block otherwise valid samples (where a next view would help). */
  const GraspEnvelopeDiagnosis& getDiagnosis () const { return diagnosis_; }

  /** \brief What went wrong in the last failed call (compute(), computeSampleStates(),
   * setPrimitivePose()); empty after a success. */
  const std::string& getLastError () const { return last_error_; }

  /** \brief Why the last successful compute() found no envelope, in words for a user (e.g.
   * "no target cell lies within the primitive's reach", or the per-cause counts of
   * GraspEnvelopeFitting::getShortfallReason()); empty when it found at least one envelope or
   * when it failed (then see getLastError()). Part of the result, not an error. */
  const std::string& getNoEnvelopeReason () const { return no_envelope_reason_; }

  /** \brief Timings and counters of the last compute(). */
  const Timing& getTiming () const { return timing_; }

  /** \brief Number of valid samples (after the cone filter) in the last compute() or
   * computeSampleStates(). */
  std::size_t getValidCount () const { return valid_count_; }

private:
  bool fail (const std::string& message);

  // The collision pass of compute() and computeSampleStates(); errors name caller_.
  bool passStates (std::vector<GraspSampleState>& states);

  bool gatherCells (std::vector<grasp_envelope::detail::FlaggedCell>& cells,
                    std::vector<Eigen::Vector3f>& target_points);

  // Unknown cells inside the target shape that the source puts in the target's shadow become target.
  std::vector<std::size_t>
  hiddenTargetCells (const OccupancySource& source, float resolution,
                     const std::vector<grasp_envelope::detail::FlaggedCell>& cells) const;
  void markHiddenTarget (const OccupancySource& source, float resolution,
                         std::vector<grasp_envelope::detail::FlaggedCell>& cells);
  void fetchSubCells (const std::vector<std::size_t>& wanted, grasp_envelope::detail::SubCells& out) const;

  PointCloudConstPtr cloud_;
  std::vector<int> target_indices_;
  std::uint32_t target_label_ = 0;
  std::uint32_t label_divisor_ = 1;
  bool use_label_ = false;
  bool has_target_ = false;
  bool cloud_dirty_ = true;
  float cached_resolution_ = 0.f;
  PointCloudOccupancySource<PointT> cloud_source_;
  OccupancySource::ConstPtr source_;
  GraspEnvelopePrimitive primitive_;
  bool has_primitive_ = false;
  bool has_pose_ = false;
  bool has_viewpoint_ = false;
  Eigen::Vector3f viewpoint_origin_ = Eigen::Vector3f::Zero ();
  Eigen::Quaternionf viewpoint_orientation_ = Eigen::Quaternionf::Identity ();
  bool has_shape_ = false;
  PrimitiveShape shape_ = PrimitiveShape::CYLINDER;
  Eigen::Isometry3f shape_pose_ = Eigen::Isometry3f::Identity ();
  float shape_radius_ = 0.f;
  float shape_height_ = 0.f;
  CollisionMap::ConstPtr map_;
  GripperModel gripper_;
  bool has_gripper_ = false;
  bool palm_unknown_occupied_ = true;
  bool fingers_unknown_occupied_ = true;
  float contact_inset_ = kDefaultContactInset;
  bool use_cone_ = false;
  bool check_approach_ = false;
  Eigen::Vector3f cone_direction_ = Eigen::Vector3f::UnitZ ();
  float cone_half_angle_ = static_cast<float> (M_PI / 4.0);
  std::size_t max_envelopes_ = 1;
  std::vector<grasp_envelope::detail::FlaggedCell> cells_;
  std::vector<std::size_t> hidden_target_; // cells markHiddenTarget() made target
  std::vector<GraspSampleState> states_;
  std::vector<Eigen::Vector3f> target_points_;
  GraspEnvelopeDiagnosis diagnosis_;
  std::string last_error_;
  std::string no_envelope_reason_;
  const char* caller_ = "pcl::GraspEnvelopeEstimation::compute";
  Timing timing_;
  std::size_t valid_count_ = 0;
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/envelope/impl/grasp_envelope_estimation.hpp>
#endif
