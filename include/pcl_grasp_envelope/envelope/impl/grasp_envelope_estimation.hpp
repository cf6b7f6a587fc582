#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_fitting.h>

#include <pcl/exceptions.h>
#include <pcl/point_types.h>
#include <pcl/type_traits.h>

#include <algorithm>
#include <chrono>
#include <cmath>

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::fail (const std::string& message)
{
  return grasp_envelope::reportError (caller_, message, &last_error_);
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::setPrimitivePose (const Eigen::Isometry3f& pose)
{
  last_error_.clear ();
  std::string reason;
  if (!isRigidTransform (pose, 1e-3f, &reason))
    return grasp_envelope::reportError ("pcl::GraspEnvelopeEstimation::setPrimitivePose",
                                        "the primitive pose is not a rigid transform: " + reason,
                                        &last_error_);
  primitive_.setPose (pose);
  has_pose_ = true;
  return true;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::setContactInset (float inset)
{
  last_error_.clear ();
  if (!std::isfinite (inset) || inset < 0.f)
    return grasp_envelope::reportError (
      "pcl::GraspEnvelopeEstimation::setContactInset",
      "the contact inset must be a finite length >= 0, not " + std::to_string (inset), &last_error_);
  contact_inset_ = inset;
  return true;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::gatherCells (std::vector<grasp_envelope::detail::FlaggedCell>& cells,
                                                   std::vector<Eigen::Vector3f>& target_points)
{
  using Clock = std::chrono::steady_clock;
  const float res = map_->getResolution ();
  const Eigen::AlignedBox3f region = grasp_envelope::detail::reachRegion (*map_, primitive_.getPose ());
  cells.clear ();
  target_points.clear ();
  // Unknown cells are needed by the conservative rules, and by the target shape under any rule:
  // those in the target's own shadow inside its solid are the target's hidden side.
  const bool want_unknown = palm_unknown_occupied_ || fingers_unknown_occupied_ || has_shape_;
  if (source_)
  {
    const auto t0 = Clock::now ();
    std::vector<OccupancyCell> occ;
    if (!source_->getCells (region, res, want_unknown, occ))
      return fail ("the occupancy source rejected the query (see the message above)");
    cells.reserve (occ.size ());
    for (const auto& c : occ)
      if (const std::uint8_t flags = grasp_envelope::detail::flagsOfLabel (c.label))
        cells.push_back ({c.index, flags});
    source_->getTargetSurfacePoints (region, target_points);
    if (target_points.empty ())
      // A source that gives no surface points (see OccupancySource::getTargetSurfacePoints()):
      // contact is certified against the centres of its target cells instead.
      for (const auto& c : cells)
        if (c.flags & grasp_envelope::detail::CELL_TARGET)
          target_points.push_back ((c.index.cast<float> ().array () + 0.5f) * res);
    markHiddenTarget (*source_, res, cells);
    timing_.cells_ms = std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
    return true;
  }
  if (!cloud_)
    return fail ("no scene: call setInputCloud() or setOccupancySource()");
  if (!has_target_)
    return fail (
      "no target: call setIndices() or setTargetLabel() (or use an occupancy source that labels the target)");
  if (use_label_ && label_divisor_ == 0)
    return fail ("the target label divisor must be positive");
  if (use_label_ && !pcl::traits::has_label<PointT>::value)
    return fail ("a target label was set but the point type has no label field (use setIndices())");
  if (!use_label_)
    for (const int idx : target_indices_)
      if (idx < 0 || static_cast<std::size_t> (idx) >= cloud_->size ())
        return fail ("target index " + std::to_string (idx) + " is out of range (the cloud has "
                     + std::to_string (cloud_->size ()) + " points)");
  if (cloud_dirty_ || cloud_source_.getCachedCellCount () == 0 || cached_resolution_ != res)
  {
    const auto t0 = Clock::now ();
    cloud_source_.setInputCloud (cloud_);
    if (has_viewpoint_)
      cloud_source_.setViewpoint (viewpoint_origin_, viewpoint_orientation_);
    else
      cloud_source_.clearViewpoint ();
    if (use_label_)
      cloud_source_.setTargetLabel (target_label_, label_divisor_);
    else
      cloud_source_.setTargetIndices (target_indices_);
    if (!cloud_source_.prepare (res))
      return fail ("the scene cloud or its target is invalid: " + cloud_source_.getLastError ());
    cloud_dirty_ = false;
    cached_resolution_ = res;
    timing_.voxelization_ms = std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
  }
  const auto t1 = Clock::now ();
  if (!cloud_source_.getFlaggedCells (region, res, want_unknown, cells))
    return fail ("the reach region of the primitive is not finite");
  cloud_source_.getTargetSurfacePoints (region, target_points);
  markHiddenTarget (cloud_source_, res, cells);
  timing_.cells_ms = std::chrono::duration<double, std::milli> (Clock::now () - t1).count ();
  return true;
}

template <typename PointT>
std::vector<std::size_t>
pcl::GraspEnvelopeEstimation<PointT>::hiddenTargetCells (
  const OccupancySource& source, float resolution,
  const std::vector<grasp_envelope::detail::FlaggedCell>& cells) const
{
  std::vector<std::size_t> hidden;
  if (!has_shape_ || !(shape_radius_ > 0.f))
    return hidden;
  const Eigen::Isometry3f to_shape = shape_pose_.inverse ();
  // Cells that may intersect the solid: centres within half a cell diagonal of it.
  const float grow = 0.5f * std::sqrt (3.f) * resolution;
  const float radius = shape_radius_ + grow, half_height = 0.5f * shape_height_ + grow;
  std::vector<std::size_t> inside;
  std::vector<Eigen::Vector3i> indices;
  for (std::size_t n = 0; n < cells.size (); ++n)
  {
    if (cells[n].flags != grasp_envelope::detail::CELL_UNKNOWN)
      continue;
    const Eigen::Vector3f c
      = to_shape * Eigen::Vector3f ((cells[n].index.template cast<float> ().array () + 0.5f) * resolution);
    const bool in = shape_ == PrimitiveShape::SPHERE
                      ? c.norm () <= radius
                      : (c.template head<2> ().norm () <= radius && std::abs (c.z ()) <= half_height);
    if (in)
    {
      inside.push_back (n);
      indices.push_back (cells[n].index);
    }
  }
  if (inside.empty ())
    return hidden;
  std::vector<std::uint8_t> shadow;
  source.getTargetShadow (indices, resolution, shadow);
  for (std::size_t i = 0; i < inside.size () && i < shadow.size (); ++i)
    if (shadow[i])
      hidden.push_back (inside[i]);
  return hidden;
}

template <typename PointT>
void
pcl::GraspEnvelopeEstimation<PointT>::markHiddenTarget (
  const OccupancySource& source, float resolution, std::vector<grasp_envelope::detail::FlaggedCell>& cells)
{
  for (const std::size_t n : hiddenTargetCells (source, resolution, cells))
  {
    cells[n].flags = grasp_envelope::detail::CELL_TARGET;
    hidden_target_.push_back (n);
  }
}

template <typename PointT>
void
pcl::GraspEnvelopeEstimation<PointT>::fetchSubCells (const std::vector<std::size_t>& wanted,
                                                     grasp_envelope::detail::SubCells& out) const
{
  using namespace grasp_envelope::detail;
  const float res = map_->getResolution ();
  out.subdivision = subCellSubdivision (res);
  out.begin.assign (1, 0);
  out.cells.clear ();
  const OccupancySource* source = source_ ? source_.get () : &cloud_source_;
  if (out.subdivision == 1)
    return;
  // Hidden-target cells stand for the target's unseen side as a whole: never split them.
  std::vector<std::uint8_t> whole (cells_.size (), 0);
  for (const std::size_t n : hidden_target_)
    whole[n] = 1;
  std::vector<OccupancyCell> coarse;
  std::vector<std::size_t> slot_of; // position in `coarse`, or npos
  constexpr std::size_t npos = ~std::size_t (0);
  for (const std::size_t n : wanted)
  {
    slot_of.push_back (whole[n] ? npos : coarse.size ());
    if (!whole[n])
      coarse.push_back ({cells_[n].index, labelOfFlags (cells_[n].flags)});
  }
  std::vector<OccupancyCell> fine;
  std::vector<std::uint32_t> begin;
  const bool want_unknown = palm_unknown_occupied_ || fingers_unknown_occupied_;
  if (!source->getSubCells (coarse, res, out.subdivision, want_unknown, fine, begin)
      || begin.size () != coarse.size () + 1)
  {
    out.begin.clear (); // no detail: every cell is its own cube
    return;
  }
  for (const std::size_t slot : slot_of)
  {
    if (slot != npos)
      for (std::uint32_t i = begin[slot]; i < begin[slot + 1]; ++i)
        out.cells.push_back ({fine[i].index, flagsOfLabel (fine[i].label)});
    out.begin.push_back (static_cast<std::uint32_t> (out.cells.size ()));
  }
  // The target's hidden side, at the fine cells' size too.
  for (const std::size_t n :
       hiddenTargetCells (*source, res / static_cast<float> (out.subdivision), out.cells))
    out.cells[n].flags = CELL_TARGET;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::computeSampleStates (std::vector<GraspSampleState>& states)
{
  caller_ = "pcl::GraspEnvelopeEstimation::computeSampleStates";
  states.clear ();
  if (!passStates (states_))
    return false;
  states = states_;
  return true;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::passStates (std::vector<GraspSampleState>& states)
{
  using Clock = std::chrono::steady_clock;
  timing_ = Timing ();
  last_error_.clear ();
  no_envelope_reason_.clear ();
  diagnosis_ = GraspEnvelopeDiagnosis ();
  valid_count_ = 0;
  states.clear ();
  if (!map_ || map_->empty ())
    return fail ("no collision map: call setCollisionMap()");
  if (!has_pose_)
    return fail ("no primitive pose: call setPrimitive() or setPrimitivePose()");
  if (!has_primitive_)
  {
    // setPrimitivePose() alone: the map's grid at that pose.
    const Eigen::Isometry3f pose = primitive_.getPose ();
    primitive_ = map_->getPrimitive ();
    primitive_.setPose (pose);
  }
  std::string reason;
  if (!isRigidTransform (primitive_.getPose (), 1e-3f, &reason))
    return fail ("the primitive pose is not a rigid transform: " + reason);
  if (!map_->isCompatible (has_gripper_ ? gripper_ : map_->getGripper (), primitive_, map_->getResolution (),
                           &reason))
    return fail (reason);
  if (use_cone_
      && (!cone_direction_.allFinite () || cone_direction_.norm () < 1e-6f || !(cone_half_angle_ > 0.f)
          || !(cone_half_angle_ <= static_cast<float> (M_PI))))
    return fail ("the approach cone needs a non-zero finite direction and a half-angle in (0, pi]");
  {
    const float limit = map_->getGripper ().maxContactInset ();
    if (contact_inset_ >= limit)
      return fail ("the contact inset (" + std::to_string (contact_inset_)
                   + " m) must be below half the gripper's smallest finger dimension ("
                   + std::to_string (limit) + " m)");
  }
  if (check_approach_ && !map_->hasApproach ())
    return fail ("approach checking needs a collision map with approach footprints (build it with an "
                 "approach stand-off); this map has none");

  hidden_target_.clear ();
  if (!gatherCells (cells_, target_points_))
    return false;
  const auto t0 = Clock::now ();
  std::vector<std::size_t> blocking;
  const grasp_envelope::detail::CollisionPassPolicy policy{palm_unknown_occupied_, fingers_unknown_occupied_,
                                                           contact_inset_};
  grasp_envelope::detail::collisionPass (
    *map_, primitive_.getPose (), cells_, target_points_, policy,
    [this] (const std::vector<std::size_t>& wanted, grasp_envelope::detail::SubCells& out)
    { fetchSubCells (wanted, out); },
    states, &timing_.pass, &blocking);
  if (check_approach_)
  {
    const auto ta = Clock::now ();
    grasp_envelope::detail::approachPass (*map_, primitive_.getPose (), cells_, palm_unknown_occupied_,
                                          fingers_unknown_occupied_, states);
    timing_.approach_ms = std::chrono::duration<double, std::milli> (Clock::now () - ta).count ();
  }
  if (use_cone_)
  {
    // Sec. IV-B: the approach axis within cone_half_angle_ of the direction.
    const Eigen::Vector3f dir = cone_direction_.normalized ();
    const float cos_half = std::cos (cone_half_angle_);
    const Eigen::Matrix3f rot = primitive_.getPose ().linear ();
    for (std::size_t n = 0; n < states.size (); ++n)
    {
      const Eigen::Vector3f z = rot * primitive_.samplePose (n).linear ().col (2);
      states[n].outside_cone = z.dot (dir) < cos_half;
    }
  }

  // The diagnosis: every sample under the first rule that removes it.
  GraspEnvelopeDiagnosis& d = diagnosis_;
  d.available = true;
  d.samples = states.size ();
  d.palm_unknown_occupied = palm_unknown_occupied_;
  d.fingers_unknown_occupied = fingers_unknown_occupied_;
  d.contact_inset = contact_inset_;
  d.unknown_cells = timing_.pass.unknown_cells;
  d.approach_checked = check_approach_;
  for (const auto& s : states)
  {
    if (!s.target_contact)
      ++d.no_target_contact;
    else if (s.palm_collision && !s.palm_unknown)
      ++d.palm_occupied;
    else if (s.palm_collision)
      ++d.palm_unknown;
    else if (!(s.q_min < s.q_max))
    {
      ++d.fingers_blocked;
      d.fingers_blocked_by_unknown += s.fingers_unknown ? 1 : 0;
    }
    else if (s.approach_blocked)
    {
      ++d.approach_blocked;
      d.approach_blocked_by_unknown += s.approach_unknown ? 1 : 0;
    }
    else if (s.outside_cone)
      ++d.outside_cone;
    else
      ++d.valid;
  }
  valid_count_ = d.valid;
  const float res = map_->getResolution ();
  d.blocking_unknown_cells = blocking.size ();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
  // The listed centres are an even subsample (every stride-th cell), so that a long list is
  // represented over its whole extent, not by its first cells.
  const std::size_t cap = GraspEnvelopeDiagnosis::kMaxListedCells;
  const std::size_t stride = std::max<std::size_t> (1, (blocking.size () + cap - 1) / cap);
  for (std::size_t i = 0; i < blocking.size (); ++i)
  {
    const Eigen::Vector3f c = (cells_[blocking[i]].index.template cast<float> ().array () + 0.5f) * res;
    d.blocking_unknown_bounds.extend (c);
    sum += c.template cast<double> ();
    if (i % stride == 0 && d.blocking_unknown_centres.size () < cap)
      d.blocking_unknown_centres.push_back (c);
  }
  if (!blocking.empty ())
    d.blocking_unknown_centroid = (sum / static_cast<double> (blocking.size ())).template cast<float> ();
  timing_.collision_ms = std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
  return true;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::compute (std::vector<GraspEnvelope>& envelopes)
{
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now ();
  envelopes.clear ();
  caller_ = "pcl::GraspEnvelopeEstimation::compute";
  if (!passStates (states_))
    return false;
  const grasp_envelope::detail::CollisionPassStats& st = timing_.pass;
  const GraspEnvelopeDiagnosis& d = diagnosis_;
  auto finish = [&] (const std::string& reason)
  {
    no_envelope_reason_ = reason;
    timing_.total_ms = std::chrono::duration<double, std::milli> (Clock::now () - t_start).count ();
    return true;
  };
  if (st.cells_in_reach == 0)
    return finish ("the scene has no occupied cell within the primitive's reach");
  if (st.target_cells == 0)
    return finish ("no target cell lies within the primitive's reach");
  if (d.no_target_contact == d.samples)
    return finish ("no sample's fingers touch the target's observed surface");
  if (d.valid + d.outside_cone == 0)
    return finish ("every sample that touches the target collides: " + d.summary ());
  if (valid_count_ == 0)
    return finish ("no valid sample lies within the approach cone: " + d.summary ());

  const auto t0 = Clock::now ();
  GraspEnvelopeFitting fitting;
  fitting.setPrimitive (primitive_);
  fitting.setSampleStates (states_);
  fitting.setMaxEnvelopes (max_envelopes_);
  if (!fitting.compute (envelopes))
    return fail ("the envelope fitting failed: " + fitting.getLastError ());
  timing_.box_search_ms = std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
  return finish (envelopes.size () < max_envelopes_ ? fitting.getShortfallReason () : "");
}
