#pragma once
// Ground truth from a whole recorded sequence, for postures built from a few of its frames: the
// depth points of every frame, each frame re-registered near the target to the frames the
// envelope used (PCL's ICP: the sequence's own poses drift by centimetres over its length), and
// a visibility consensus that tells measured surfaces from artefacts (mixed pixels at depth
// edges, which most frames see straight through). Shares no code with the library's collision
// pass, occupancy sources or tracker; the gripper solids are those of gripper_oracle.h.

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "support/gripper_oracle.h"

namespace pcl_ge_test
{

/** One frame of the sequence: raw depth (millimetres unless depth_scale says otherwise), pinhole
 * intrinsics and camera-to-world pose. */
struct OracleFrame
{
  int id = 0;
  int width = 0, height = 0;
  std::vector<std::uint16_t> depth; ///< raw units, 0 or 65535: no measurement
  float depth_scale = 1000.f;       ///< raw units per metre
  float fx = 0.f, fy = 0.f, cx = 0.f, cy = 0.f;
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  bool used = false; ///< one of the frames the envelope was built from

  float depthAt (int u, int v) const;
};

/** What the sequence says about one posture. */
struct SequenceVerdict
{
  std::size_t raw_hits = 0;  ///< points of any frame inside the palm or a finger over [q_min, q_max]
  std::size_t hits = 0;      ///< of those, points the consensus keeps as surfaces
  std::size_t artefacts = 0; ///< of those, points most frames see through
  bool contact = false;      ///< closing from q_max, the first surface point met is a target point
  int first_frame = -1;      ///< frame of the first surface point a hit came from (-1: none)
  Eigen::Vector3f first_hit = Eigen::Vector3f::Zero (); ///< that point, world frame
  bool first_in_palm = false;                           ///< ... in the palm (else in a finger)
  int met_frame = -1;                                   ///< frame of the first point met closing (-1: none)
  Eigen::Vector3f met = Eigen::Vector3f::Zero ();       ///< that point, world frame
};

/** The sequence oracle (see the file comment). */
class SequenceOracle
{
public:
  /** The frames (every frame of the sequence, the envelope's flagged `used`). */
  explicit SequenceOracle (std::vector<OracleFrame> frames) : frames_ (std::move (frames)) {}

  /** Re-registers every frame that was not used to the used frames' points within \a radius of
   * \a centre (point-to-point ICP, correspondences within 5 cm); a frame whose fitness (mean
   * squared distance of pairs within 2 cm) exceeds \a max_fitness is rejected. Then collects
   * the accepted frames' points within \a radius (every \a stride pixels).
   * \return the number of frames accepted (used frames included) */
  std::size_t prepare (const Eigen::Vector3f& centre, float radius, float max_fitness, int stride);

  /** Frames rejected by prepare(), and the largest shift ICP gave an accepted one at the centre. */
  const std::vector<int>& rejectedFrames () const { return rejected_; }
  float largestShift () const { return largest_shift_; }
  std::size_t pointCount () const { return points_.size (); }

  /** A point measured by frame \a own is an artefact when at least 10 frames see clearly through
   * it (their depth, over a 3 × 3 window, more than 2 cm beyond) and they outnumber those that
   * measure it within 1 cm three to one. */
  bool isArtefact (const Eigen::Vector3f& p, int own, int* through = nullptr, int* confirm = nullptr) const;

  /** Checks one posture (gripper to world, pre-grasp openings [q_min, q_max]); \a is_target
   * says which world points belong to the target. A point of a re-registered frame counts as
   * inside a solid only when it lies deeper than that frame's registration residual (the RMS of
   * its ICP pairs): the ground truth is no more accurate than that. */
  SequenceVerdict check (const OracleGripper& g, const Eigen::Isometry3f& gripper_to_map, float q_min,
                         float q_max, const std::function<bool (const Eigen::Vector3f&)>& is_target) const;

private:
  std::vector<OracleFrame> frames_;
  std::vector<Eigen::Vector3f> points_;
  std::vector<int> point_frame_; // index into frames_
  std::vector<int> rejected_;
  std::vector<std::uint8_t> accepted_;
  std::vector<float> tolerance_; // per frame: its registration's RMS residual (0 for the used frames)
  float largest_shift_ = 0.f;
};

} // namespace pcl_ge_test
