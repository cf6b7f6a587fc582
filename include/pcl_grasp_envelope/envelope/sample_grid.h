#pragma once

#include <pcl_grasp_envelope/common/primitive_shape.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

namespace pcl
{

/** \brief A sample grid sized to the target and the gripper, in place of the paper's fixed
 * ranges: the paper's grid (distances 0.1–0.3 m, heights ±0.1 m) suits its gripper and
 * shelf-sized objects, but a short-fingered gripper never reaches a target from 0.1 m, and
 * for a small object most of the grid lies where no finger can touch it.
 *
 * Same sample counts as the paper (15 × 100 × 7), over:
 * - distance d (cylinder) or r (sphere) from the target's axis or centre: from radius + 5 mm
 *   (the palm's face just clear of the surface) to radius + the gripper's reach along its
 *   approach axis (the farthest a finger gets from the palm face over all openings), since
 *   from farther out no finger can touch the target;
 * - cylinder height h: ±height/2 (the fingers' centre within the object's extent);
 * - sphere inclination θ: [0, π/2] as in the paper.
 * Ends are rounded outwards to 5 mm so that targets of about the same size share a grid and
 * thus a cached collision map.
 * \param[in] shape cylinder or sphere
 * \param[in] radius target radius, metres (> 0)
 * \param[in] height cylinder height, metres (> 0; ignored for the sphere)
 * \param[in] gripper the gripper whose reach bounds the distances
 * \return the grid, posed at the map origin (set its pose to the target's)
 * \throws pcl::BadArgumentException for a non-positive or non-finite size */
GraspEnvelopePrimitive fitSampleGrid (PrimitiveShape shape, float radius, float height,
                                      const GripperModel& gripper);

} // namespace pcl
