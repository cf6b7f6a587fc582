#pragma once

#include <pcl_grasp_envelope/tsdf/multi_tsdf_map.h>
#include <pcl_grasp_envelope/tsdf/projective_frame.h>

#include <cstdint>
#include <map>
#include <vector>

namespace pcl
{

class InstanceLabelRenderer;

/** \brief The object segments of one frame: label → indices (u + width·v, ascending) of the
 * pixels with depth that carry it. */
using FrameSegments = std::map<std::uint32_t, std::vector<int>>;

/** \brief Collects the object segments of \a frame: every pixel with depth (> 0) whose label
 * is not \a background_label and that is not carve-only.
 * \param[in] frame a frame with labels (ProjectiveFrame::labels sized for it)
 * \param[in] background_label the label of background pixels
 * \param[out] segments the segments (cleared first)
 * \return the number of pixels with depth (background and carve-only ones included) */
std::size_t collectFrameSegments (const ProjectiveFrame& frame, std::uint32_t background_label,
                                  FrameSegments& segments);

/** \brief Decides which instance of \a map each segment of \a frame belongs to, as
 * MultiTSDFMapParameters::label_mode says.
 *
 * CONSISTENT_IDS: a segment joins the instance with its label, or starts one with that id.
 * PER_FRAME_SEGMENTS: \a renderer draws the map's label image from the frame's camera; a
 * pixel of a segment overlaps an instance where that instance is rendered within
 * association_depth_tolerance of the measured depth; segments and instances are matched one
 * to one, greedily by decreasing intersection over union (at least min_association_iou),
 * and an unmatched segment starts a new instance with the next free id
 * (MultiTSDFMap::getNextInstanceId() onwards). In both modes a segment of fewer than
 * min_segment_pixels pixels starts no instance (FrameAssociation::ignored_segments).
 *
 * \param[in] map the map the frame will be integrated into (not changed)
 * \param[in] frame the frame (its depth, intrinsics and pose)
 * \param[in] segments the frame's segments (collectFrameSegments())
 * \param[in,out] renderer keeps the map's meshes between frames (PER_FRAME_SEGMENTS only)
 * \return the decisions: FrameAssociation::new_instances lists ids not yet in \a map */
FrameAssociation associateSegments (const MultiTSDFMap& map, const ProjectiveFrame& frame,
                                    const FrameSegments& segments, InstanceLabelRenderer& renderer);

} // namespace pcl
