#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/pose_utils.h>
#include <pcl_grasp_envelope/visualization/envelope_selection.h>

#include <algorithm>
#include <limits>
#include <sstream>

namespace
{

std::string
formatIndex (const pcl::EnvelopeSelection::Index& index)
{
  std::ostringstream s;
  s << "(" << index[0] << ", " << index[1] << ", " << index[2] << ")";
  return s.str ();
}

// ((value + step) mod n), non-negative also for negative steps.
std::size_t
wrapped (std::size_t value, int step, std::size_t n)
{
  const long m = static_cast<long> (n);
  return static_cast<std::size_t> (((static_cast<long> (value) + step) % m + m) % m);
}

} // namespace

bool
pcl::EnvelopeSelection::setEnvelopes (const std::vector<GraspEnvelope>& envelopes)
{
  last_error_.clear ();
  for (std::size_t e = 0; e < envelopes.size (); ++e)
    for (std::size_t m = 0; m < envelopes[e].samples.size (); ++m)
    {
      std::string why;
      if (!isRigidTransform (envelopes[e].samples[m].pose, 1e-3f, &why))
        return grasp_envelope::reportError (
          "pcl::EnvelopeSelection::setEnvelopes",
          "envelope " + std::to_string (e) + " (rank " + std::to_string (envelopes[e].rank) + "), member "
            + std::to_string (m) + " " + formatIndex (envelopes[e].samples[m].index)
            + ": the pose is not rigid (" + why + ")",
          &last_error_);
    }
  envelopes_ = envelopes;
  current_envelope_ = 0;
  current_sample_ = envelopes_.empty () ? 0 : centreMember (envelopes_.front ());
  return true;
}

const pcl::GraspEnvelope*
pcl::EnvelopeSelection::getEnvelope () const
{
  return envelopes_.empty () ? nullptr : &envelopes_[current_envelope_];
}

const pcl::GraspEnvelopeMember*
pcl::EnvelopeSelection::getSample () const
{
  const GraspEnvelope* envelope = getEnvelope ();
  return envelope && !envelope->samples.empty () ? &envelope->samples[current_sample_] : nullptr;
}

std::size_t
pcl::EnvelopeSelection::centreMember (const GraspEnvelope& envelope)
{
  if (envelope.samples.empty ())
    return 0;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero ();
  for (const auto& m : envelope.samples)
    mean += m.pose.translation ();
  mean /= static_cast<float> (envelope.samples.size ());
  std::size_t best = 0;
  float best_distance = std::numeric_limits<float>::infinity ();
  for (std::size_t i = 0; i < envelope.samples.size (); ++i)
  {
    const float d = (envelope.samples[i].pose.translation () - mean).squaredNorm ();
    if (d < best_distance)
    {
      best_distance = d;
      best = i;
    }
  }
  return best;
}

bool
pcl::EnvelopeSelection::setCurrentEnvelope (std::size_t position)
{
  last_error_.clear ();
  if (position >= envelopes_.size ())
    return grasp_envelope::reportError ("pcl::EnvelopeSelection::setCurrentEnvelope",
                                        "there is no envelope at position " + std::to_string (position) + " ("
                                          + std::to_string (envelopes_.size ()) + " envelopes)",
                                        &last_error_);
  current_envelope_ = position;
  current_sample_ = centreMember (envelopes_[position]);
  return true;
}

bool
pcl::EnvelopeSelection::setCurrentEnvelopeByRank (int rank)
{
  last_error_.clear ();
  for (std::size_t e = 0; e < envelopes_.size (); ++e)
    if (envelopes_[e].rank == rank)
      return setCurrentEnvelope (e);
  return grasp_envelope::reportError ("pcl::EnvelopeSelection::setCurrentEnvelopeByRank",
                                      "there is no envelope of rank " + std::to_string (rank) + " ("
                                        + std::to_string (envelopes_.size ()) + " envelopes)",
                                      &last_error_);
}

bool
pcl::EnvelopeSelection::setSample (const Index& index)
{
  const char* where = "pcl::EnvelopeSelection::setSample";
  last_error_.clear ();
  if (envelopes_.empty ())
    return grasp_envelope::reportError (where, "no envelopes are set", &last_error_);
  const auto& members = envelopes_[current_envelope_].samples;
  for (std::size_t i = 0; i < members.size (); ++i)
    if (members[i].index == index)
    {
      current_sample_ = i;
      return true;
    }
  return grasp_envelope::reportError (where,
                                      "sample " + formatIndex (index)
                                        + " is not a member of the envelope of rank "
                                        + std::to_string (envelopes_[current_envelope_].rank) + " ("
                                        + std::to_string (members.size ()) + " members)",
                                      &last_error_);
}

void
pcl::EnvelopeSelection::stepEnvelope (int step)
{
  if (envelopes_.empty ())
    return;
  setCurrentEnvelope (wrapped (current_envelope_, step, envelopes_.size ()));
}

void
pcl::EnvelopeSelection::stepSample (int step)
{
  const GraspEnvelope* envelope = getEnvelope ();
  if (!envelope || envelope->samples.empty ())
    return;
  current_sample_ = wrapped (current_sample_, step, envelope->samples.size ());
}

pcl::EnvelopeSelection::Change
pcl::EnvelopeSelection::applyKey (const std::string& key_sym)
{
  if (key_sym == "period" || key_sym == "comma")
  {
    stepEnvelope (key_sym == "period" ? 1 : -1);
    return Change::ENVELOPE;
  }
  if (key_sym == "bracketright" || key_sym == "bracketleft")
  {
    stepSample (key_sym == "bracketright" ? 1 : -1);
    return Change::SAMPLE;
  }
  return Change::NONE;
}

std::vector<std::size_t>
pcl::EnvelopeSelection::getDrawnMembers (std::size_t max_glyphs) const
{
  std::vector<std::size_t> positions;
  const GraspEnvelope* envelope = getEnvelope ();
  if (!envelope)
    return positions;
  const std::size_t n = envelope->samples.size ();
  if (n <= max_glyphs)
  {
    for (std::size_t i = 0; i < n; ++i)
      positions.push_back (i);
    return positions;
  }
  for (std::size_t g = 0; g < max_glyphs; ++g)
    positions.push_back (max_glyphs > 1 ? g * (n - 1) / (max_glyphs - 1) : 0);
  if (std::find (positions.begin (), positions.end (), current_sample_) == positions.end ())
    positions.push_back (current_sample_);
  return positions;
}
