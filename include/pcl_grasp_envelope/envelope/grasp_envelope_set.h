#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Wall-clock times of one extraction, milliseconds. */
struct GraspEnvelopeTiming
{
  double collision = 0.0;  ///< collision pass (Sec. III-C)
  double box_search = 0.0; ///< box search and envelope construction (Sec. III-D)
  double total = 0.0;      ///< the whole extraction
};

/** \brief The result of one envelope extraction and its JSON form, `format:
 * "pcl_grasp_envelope/1"` (docs/envelope_json.md).
 *
 * Everything is in the map frame except the gripper solids (gripper frame). The document:
 * \code{.json}
 * {"format": "pcl_grasp_envelope/1", "frame": "map",
 *  "primitive": {"type": "cylinder", "pose": [x,y,z,qx,qy,qz,qw],
 *                "axes": [{"name": "d", "min": 0.1, "max": 0.3, "samples": 15, "wrap": false}, …]},
 *  "gripper": {"name": …, "palm": {"center": […], "size": […]},
 *              "finger": {"base": […], "length": L, "width": w, "thickness": t}, "q_open": …},
 *  "map_resolution": 0.01,
 *  "envelopes": [{"rank": 0, "quality": 161,
 *                 "index_box": {"lo": [i,j,k], "hi": [i,j,k]},     // hi < lo: crosses a wrap border
 *                 "bounds": {"d": [lo, hi], "alpha": [lo, hi], "h": [lo, hi]},
 *                 "q_min": …, "q_max": …,
 *                 "constraints": [{"type": "plane", "applies_to": "position", "normal": […], "offset": c},
 * …], "samples": [{"index": [i,j,k], "pose": […], "q_min": …, "q_max": …}, …]}], "timing_ms": {"collision":
 * …, "box_search": …, "total": …}, "reason": "…"}                                                   // only
 * when there is one \endcode Constraint objects by type (see CartesianConstraint): "plane" {normal, offset:
 * normal·p ≤ offset}; "distance_to_axis" {point, direction, min, max}; "distance_to_point" {point, min, max};
 * "polar_angle" {point, axis, min, max}; "angular_sector" {point, axis, reference, min, max}; "approach_cone"
 * {axis, half_angle} with "applies_to": "approach_axis" (the gripper's z axis); all others apply to the
 * gripper's origin ("position").
 *
 * A full index box along a wrap axis (a ring) is written lo = 0, hi = n − 1.
 */
struct GraspEnvelopeSet
{
  using Ptr = std::shared_ptr<GraspEnvelopeSet>;
  using ConstPtr = std::shared_ptr<const GraspEnvelopeSet>;

  /** \brief The format tag written and required by the reader. */
  static constexpr const char* kFormat = "pcl_grasp_envelope/1";

  GraspEnvelopePrimitive primitive;     ///< grid and pose in the map frame
  GripperModel gripper;                 ///< the idealized gripper the envelopes are valid for
  float map_resolution = 0.f;           ///< collision-map resolution, metres (0: unknown)
  std::vector<GraspEnvelope> envelopes; ///< ranked 0, 1, …
  GraspEnvelopeTiming timing_ms;        ///< extraction times
  std::string reason;                   ///< why there are no / fewer envelopes (may be empty)

  /** \brief The JSON document; \a include_samples false leaves out the member lists (a reader
   * then sees "samples": []). Floats are written in their shortest exact decimal form. */
  std::string toJson (int indent = 2, bool include_samples = true) const;

  /** \brief Parses and validates a document written by toJson(): format tag, frame "map",
   * primitive type and axes, rigid pose, gripper, map resolution ≥ 0, and per envelope its
   * rank (= its position in the list), an index box that fits the grid (hi < lo only on a
   * wrap axis), bounds matching the box, finite q_min < q_max within [0, q_open] of the
   * gripper, quality ≤ the box volume, members inside the box, distinct, as many
   * as the quality, with poses matching the primitive's samples and intervals containing the
   * envelope's, well-formed constraints. False with the reason (naming the field and the
   * envelope) in \a why; \a out is untouched then. */
  static bool fromJson (const std::string& text, GraspEnvelopeSet& out, std::string* why = nullptr);

  /** \brief Writes toJson() to \a path; false with a PCL_ERROR when it cannot be written. */
  bool save (const std::string& path, int indent = 2, bool include_samples = true) const;

  /** \brief Reads and validates an envelope JSON file (see fromJson). */
  static bool load (const std::string& path, GraspEnvelopeSet& out, std::string* why = nullptr);
};

} // namespace pcl
