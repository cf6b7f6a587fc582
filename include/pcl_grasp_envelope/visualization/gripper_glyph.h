#pragma once

#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <Eigen/Geometry>

#include <array>
#include <vector>

namespace pcl
{

/** \brief The three solids of one gripper posture as drawn by the viewer: the palm box and the
 * two finger boxes at one opening, in the map frame (metres).
 *
 * Built from the idealized gripper of docs/architecture.md ("gripper solids"): the boxes are exactly
 * GripperModel::palmBox() / fingerBox(±1, q) moved by the posture's map pose, so what the
 * viewer shows is what the collision check used. */
struct GripperGlyph
{
  OrientedBox palm;         ///< palm box, map frame
  OrientedBox finger_plus;  ///< +y finger at the glyph's opening, map frame
  OrientedBox finger_minus; ///< −y finger at the glyph's opening, map frame
  float opening = 0.f;      ///< the opening q the fingers are drawn at, radians

  /** \brief The boxes in drawing order (palm, +y finger, −y finger). */
  std::array<const OrientedBox*, 3> boxes () const { return {&palm, &finger_plus, &finger_minus}; }
};

/** \brief Glyph of \a gripper at map pose \a gripper_in_map (gripper frame → map frame) with the
 * fingers at opening \a q (radians, clamped to [0, q_open]).
 * \param[in] gripper the gripper model
 * \param[in] gripper_in_map the posture, gripper frame → map frame
 * \param[in] q the opening, radians */
GripperGlyph makeGripperGlyph (const GripperModel& gripper, const Eigen::Isometry3f& gripper_in_map, float q);

/** \brief The opening a member posture is drawn at: the middle of its valid range
 * [q_min, q_max] (radians), clamped to [0, q_open]; q_open / 2 when the range is empty or not
 * finite.
 * \param[in] gripper the gripper model (its q_open)
 * \param[in] q_min lower end of the posture's valid openings, radians
 * \param[in] q_max upper end of the posture's valid openings, radians */
float glyphOpening (const GripperModel& gripper, float q_min, float q_max);

/** \brief One cell of a posture's footprint (paper Sec. III-B: the cells the gripper's palm
 * and finger sweep occupy, as the collision map stores them). */
struct FootprintCell
{
  /** \brief Which solid covers the cell. */
  enum class Part
  {
    PALM,  ///< the palm box
    FINGER ///< a finger box at some opening
  };

  Eigen::Vector3i cell = Eigen::Vector3i::Zero ();   ///< integer cell of the primitive-frame grid
  Eigen::Vector3f center = Eigen::Vector3f::Zero (); ///< cell centre in the map frame, metres
  Part part = Part::PALM;                            ///< palm or finger sweep
  OpeningInterval openings; ///< FINGER: hull of the openings q at which a finger covers the cell
};

/** \brief Footprint of one posture by voxelizing the exact gripper solids: every cell of a grid
 * of edge \a resolution (metres), aligned with the primitive frame (cell (i, j, k) spans
 * [i·res, (i+1)·res) × … in that frame), whose centre lies in the palm box (PALM) or in a finger
 * box at some q ∈ [0, q_open] (FINGER, with the hull of those q). Palm wins where both cover
 * a cell.
 *
 * \param gripper the gripper model
 * \param gripper_in_primitive the posture, gripper frame → primitive frame
 * \param primitive_in_map the primitive's pose in the map frame (cell centres are returned in
 *        the map frame)
 * \param resolution cell edge, metres (> 0; a non-positive or non-finite value yields no cells)
 * \param margin grow each solid by this much (metres, ≥ 0) on every face before testing a
 *        cell centre; resolution·√3/2 gives every cell the solids touch */
std::vector<FootprintCell> voxelizeGripperFootprint (const GripperModel& gripper,
                                                     const Eigen::Isometry3f& gripper_in_primitive,
                                                     const Eigen::Isometry3f& primitive_in_map,
                                                     float resolution, float margin = 0.f);

} // namespace pcl
