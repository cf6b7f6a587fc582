#pragma once

#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_fitting.h>

#include <pcl/exceptions.h>
#include <pcl/point_types.h>
#include <pcl/type_traits.h>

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
  return true;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::gatherCells (std::vector<grasp_envelope::detail::FlaggedCell>& cells)
{
  using Clock = std::chrono::steady_clock;
  const float res = map_->getResolution ();
  const Eigen::AlignedBox3f region = grasp_envelope::detail::reachRegion (*map_, primitive_.getPose ());
  cells.clear ();
  if (source_)
  {
    const auto t0 = Clock::now ();
    std::vector<OccupancyCell> occ;
    if (!source_->getCells (region, res, palm_unknown_occupied_ || fingers_unknown_occupied_, occ))
      return fail ("the occupancy source rejected the query (see the message above)");
    cells.reserve (occ.size ());
    for (const auto& c : occ)
    {
      std::uint8_t flags = 0;
      switch (c.label)
      {
      case CellLabel::TARGET:
        flags = grasp_envelope::detail::CELL_TARGET;
        break;
      case CellLabel::OTHER_OBJECT:
      case CellLabel::BACKGROUND:
        flags = grasp_envelope::detail::CELL_OBSTACLE;
        break;
      case CellLabel::UNKNOWN:
        flags = grasp_envelope::detail::CELL_UNKNOWN;
        break;
      case CellLabel::FREE:
        break;
      }
      if (flags)
        cells.push_back ({c.index, flags});
    }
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
  if (!cloud_source_.getFlaggedCells (region, res, cells))
    return fail ("the reach region of the primitive is not finite");
  timing_.cells_ms = std::chrono::duration<double, std::milli> (Clock::now () - t1).count ();
  return true;
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::computeSampleStates (std::vector<GraspSampleState>& states)
{
  caller_ = "pcl::GraspEnvelopeEstimation::computeSampleStates";
  return passStates (states);
}

template <typename PointT>
bool
pcl::GraspEnvelopeEstimation<PointT>::passStates (std::vector<GraspSampleState>& states)
{
  using Clock = std::chrono::steady_clock;
  timing_ = Timing ();
  last_error_.clear ();
  no_envelope_reason_.clear ();
  valid_count_ = 0;
  states.clear ();
  if (!map_ || map_->empty ())
    return fail ("no collision map: call setCollisionMap()");
  if (!has_primitive_)
    primitive_ = GraspEnvelopePrimitive (map_->getPrimitive ().getType ());
  std::string reason;
  if (!isRigidTransform (primitive_.getPose (), 1e-3f, &reason))
    return fail ("the primitive pose is not a rigid transform: " + reason);
  if (!map_->isCompatible (has_gripper_ ? gripper_ : map_->getGripper (), primitive_, map_->getResolution (),
                           &reason))
    return fail (reason);
  if (use_cone_
      && (!cone_direction_.allFinite () || cone_direction_.norm () < 1e-6f || !(cone_width_ > 0.f)
          || !(cone_width_ <= static_cast<float> (2.0 * M_PI))))
    return fail ("the approach cone needs a non-zero finite direction and a width in (0, 2 pi]");

  if (!gatherCells (cells_))
    return false;
  const auto t0 = Clock::now ();
  grasp_envelope::detail::collisionPass (*map_, primitive_.getPose (), cells_, palm_unknown_occupied_,
                                         fingers_unknown_occupied_, states, &timing_.pass);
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

  const auto t0 = Clock::now ();
  std::vector<GraspSampleState> filtered = states_;
  std::size_t contact = 0;
  for (const auto& s : states_)
    contact += s.target_contact ? 1 : 0;
  if (contact == 0)
    return finish ("no sample's fingers touch the target");
  if (use_cone_)
  {
    // Sec. IV-B: the approach axis within a cone of full width cone_width_ about the direction.
    const Eigen::Vector3f dir = cone_direction_.normalized ();
    const float cos_half = std::cos (0.5f * cone_width_);
    const Eigen::Matrix3f rot = primitive_.getPose ().linear ();
    for (std::size_t n = 0; n < filtered.size (); ++n)
      if (filtered[n].valid ())
      {
        const Eigen::Vector3f z = rot * primitive_.samplePose (n).linear ().col (2);
        if (z.dot (dir) < cos_half)
          filtered[n].target_contact = false; // excluded: passed to the box search as invalid
      }
  }
  std::size_t valid_before_cone = 0;
  for (std::size_t n = 0; n < states_.size (); ++n)
  {
    valid_before_cone += states_[n].valid () ? 1 : 0;
    valid_count_ += filtered[n].valid () ? 1 : 0;
  }
  if (valid_before_cone == 0)
    return finish ("every sample that touches the target collides (palm hit, or the fingers meet an obstacle "
                   "before the target)");
  if (valid_count_ == 0)
    return finish ("no valid sample lies within the approach cone");

  GraspEnvelopeFitting fitting;
  fitting.setPrimitive (primitive_);
  fitting.setSampleStates (filtered);
  fitting.setMaxEnvelopes (max_envelopes_);
  if (!fitting.compute (envelopes))
    return fail ("the envelope fitting failed: " + fitting.getLastError ());
  timing_.box_search_ms = std::chrono::duration<double, std::milli> (Clock::now () - t0).count ();
  return finish (envelopes.empty () ? fitting.getShortfallReason () : "");
}
