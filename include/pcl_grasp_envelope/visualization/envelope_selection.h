#pragma once

#include <pcl_grasp_envelope/envelope/grasp_envelope.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Which grasp envelope and which of its member samples the viewer shows, and how the
 * viewer's keys step through them. Plain data: no display, no VTK.
 *
 * The envelopes are kept in the order given (best first). Choosing an envelope chooses its
 * centre member (centreMember()); stepping wraps around at both ends.
 *
 * Keys (applyKey(), X key symbols as VTK reports them): "period" / "comma" ('.' / ',') next /
 * previous envelope, "bracketright" / "bracketleft" (']' / '[') next / previous sample.
 */
class EnvelopeSelection
{
public:
  using Ptr = std::shared_ptr<EnvelopeSelection>;            ///< shared pointer to a selection
  using ConstPtr = std::shared_ptr<const EnvelopeSelection>; ///< shared pointer to a const selection
  using Index = GraspEnvelopePrimitive::Index;               ///< grid index (i, j, k) of a sample

  /** \brief What a key changed. */
  enum class Change
  {
    NONE,     ///< not one of the selection's keys: nothing changed
    ENVELOPE, ///< another envelope (and its centre member) is current
    SAMPLE    ///< another sample of the current envelope is chosen
  };

  /** \brief Replaces the envelopes (best first) and makes the first current with its centre
   * member chosen.
   * \param[in] envelopes the envelopes, best first; member poses gripper frame → map frame
   * \return false, logged and in getLastError() (naming the envelope and the member), when a
   * member's pose is not rigid; nothing is changed then */
  bool setEnvelopes (const std::vector<GraspEnvelope>& envelopes);

  /** \brief The envelopes, best first. */
  const std::vector<GraspEnvelope>& getEnvelopes () const { return envelopes_; }

  /** \brief True when there are no envelopes. */
  bool empty () const { return envelopes_.empty (); }

  /** \brief Makes the envelope at position \a position (0 = best) current and chooses its
   * centre member.
   * \param[in] position index into getEnvelopes()
   * \return false, logged and in getLastError(), when there is no such envelope (nothing
   * changes) */
  bool setCurrentEnvelope (std::size_t position);

  /** \brief Makes the envelope whose rank is \a rank current (see setCurrentEnvelope()).
   * \param[in] rank the envelope's GraspEnvelope::rank (0 for the best)
   * \return false, logged and in getLastError(), when there is none */
  bool setCurrentEnvelopeByRank (int rank);

  /** \brief Position of the current envelope (0 when there are none). */
  std::size_t getCurrentEnvelope () const { return current_envelope_; }

  /** \brief The current envelope, or null when there are none. */
  const GraspEnvelope* getEnvelope () const;

  /** \brief Chooses the member with grid index \a index of the current envelope.
   * \param[in] index the member's grid index (i, j, k)
   * \return false, logged and in getLastError(), when the current envelope has no such member
   * (nothing changes) */
  bool setSample (const Index& index);

  /** \brief Position of the chosen sample in the current envelope's member list. */
  std::size_t getSamplePosition () const { return current_sample_; }

  /** \brief The chosen member, or null when the current envelope has none. */
  const GraspEnvelopeMember* getSample () const;

  /** \brief Steps the current envelope by \a step (wrapping around); chooses its centre member. */
  void stepEnvelope (int step);

  /** \brief Steps the chosen sample within the current envelope by \a step (wrapping around). */
  void stepSample (int step);

  /** \brief Applies the viewer key \a key_sym (see the class description) and says what changed. */
  Change applyKey (const std::string& key_sym);

  /** \brief Positions of the members of the current envelope the viewer draws as glyphs: all
   * when there are at most \a max_glyphs, else \a max_glyphs spread evenly over the list (first
   * and last included) plus the chosen sample when it is not among them. */
  std::vector<std::size_t> getDrawnMembers (std::size_t max_glyphs) const;

  /** \brief The member nearest to the members' mean position: a representative posture in the
   * middle of \a envelope, whatever order its members are listed in (0 when it has none). */
  static std::size_t centreMember (const GraspEnvelope& envelope);

  /** \brief Why the last setEnvelopes(), setCurrentEnvelope*() or setSample() failed; empty after a
   * success. */
  const std::string& getLastError () const { return last_error_; }

private:
  std::vector<GraspEnvelope> envelopes_;
  std::size_t current_envelope_ = 0;
  std::size_t current_sample_ = 0;
  std::string last_error_;
};

} // namespace pcl
