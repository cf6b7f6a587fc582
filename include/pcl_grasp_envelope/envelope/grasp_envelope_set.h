#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_diagnosis.h>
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

/** \brief A camera view proposed for observing the unknown cells that block otherwise valid
 * samples (written as "next_best_view"; see the pipeline's next-view step). */
struct ProposedView
{
  bool available = false; ///< a view was planned (false: the key is not written)
  bool found = false;     ///< some candidate observes blocking cells; camera_to_map is then that view
  /** \brief Camera-to-map pose (camera optical frame: z towards the target, x right, y down). */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
  float distance = 0.f;           ///< camera to target centre, metres
  std::size_t observed_cells = 0; ///< blocking cells the view observes
  std::size_t blocking_cells = 0; ///< blocking cells planned for
  bool unknown_occludes = true;   ///< whether unknown cells blocked lines of sight in the plan
  std::string reason;             ///< why none was found (empty when found)
};

/** \brief The result of one envelope extraction and its JSON form, `"format":
 * "pcl_grasp_envelope/1"`, specified field by field in docs/envelope_json.md.
 *
 * Everything is in the map frame except the gripper solids (gripper frame); lengths in
 * metres, angles and openings in radians, times in milliseconds. A document has "format",
 * "frame" ("map"), "primitive" (type, pose [x, y, z, qx, qy, qz, qw], axes), "gripper" (the
 * object of GripperModel::toJson()), "map_resolution", "envelopes" (per envelope: rank,
 * quality, index_box {lo, hi}, bounds per axis, q_min, q_max, constraints, samples),
 * "timing_ms" and, only when there is one, "reason" (no_envelope_reason) and "diagnosis"
 * (the per-rule counts and blocking unknown cells; optional, readers of the same format
 * version that do not know it ignore it). An index box with
 * hi < lo along the wrap axis crosses its border; a whole ring is written lo = 0, hi = n − 1.
 *
 * Reading validates everything a consumer relies on (see fromJson()); a failed read leaves
 * the set unchanged and says why in getLastError().
 */
struct GraspEnvelopeSet
{
  using Ptr = std::shared_ptr<GraspEnvelopeSet>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GraspEnvelopeSet>; ///< shared pointer to const

  /** \brief The format tag written and required by the reader. */
  static constexpr const char* kFormat = "pcl_grasp_envelope/1";

  GraspEnvelopePrimitive primitive;     ///< grid and pose in the map frame
  GripperModel gripper;                 ///< the idealized gripper the envelopes are valid for
  float map_resolution = 0.f;           ///< collision-map resolution, metres (0: unknown)
  std::vector<GraspEnvelope> envelopes; ///< ranked 0, 1, …
  GraspEnvelopeTiming timing_ms;        ///< extraction times
  /** \brief Why there is no envelope (GraspEnvelopeEstimation::getNoEnvelopeReason()), written
   * as "reason"; empty when there are envelopes. Part of the result, not an error. */
  std::string no_envelope_reason;

  /** \brief Why samples are not valid, rule by rule, and where the blocking unknown cells are
   * (GraspEnvelopeEstimation::getDiagnosis()); written as "diagnosis" when available. */
  GraspEnvelopeDiagnosis diagnosis;

  /** \brief The proposed next camera view; written as "next_best_view" when available. */
  ProposedView next_view;

  /** \brief The JSON document.
   * \param[in] indent spaces per level; -1 for one line
   * \param[in] include_samples false leaves out the member lists (a reader then sees
   * "samples": [])
   *
   * Floats are written in their shortest exact decimal form. */
  std::string toJson (int indent = 2, bool include_samples = true) const;

  /** \brief Replaces this set by the document \a text, written by toJson(), after validating
   * it: format tag, frame "map", primitive type and axes, rigid pose, gripper, map resolution
   * ≥ 0, and per envelope its rank (= its position in the list), an index box that fits the
   * grid (hi < lo only on a wrap axis), bounds matching the box, finite q_min < q_max within
   * [0, q_open] of the gripper, quality ≤ the box volume, members inside the box, distinct,
   * as many as the quality, with poses matching the primitive's samples and intervals
   * containing the envelope's, well-formed constraints, non-negative times.
   * \return false, logged and in getLastError() (naming the field and the envelope, e.g.
   * "envelope JSON: \"envelopes[0].bounds.d\" ... does not match the index box"); the set is
   * unchanged then */
  bool fromJson (const std::string& text);

  /** \brief Writes toJson() to \a path, through a temporary file beside it
   * (writeFileAtomically()): a failed write leaves an existing file untouched.
   * \param[in] path the file to write
   * \param[in] indent as toJson()
   * \param[in] include_samples as toJson()
   * \param[out] error receives the reason when not null (a const operation keeps no last error)
   * \return false, logged, when the file cannot be written */
  bool save (const std::string& path, int indent = 2, bool include_samples = true,
             std::string* error = nullptr) const;

  /** \brief Replaces this set by the envelope JSON file \a path (validated as fromJson());
   * false, logged and in getLastError(), when it cannot be read or is invalid. */
  bool load (const std::string& path);

  /** \brief Why the last load() or fromJson() failed; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  std::string last_error_;
};

} // namespace pcl
