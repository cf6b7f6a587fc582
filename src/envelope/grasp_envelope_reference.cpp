#include <pcl_grasp_envelope/envelope/grasp_envelope_reference.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <cmath>
#include <sstream>

void
pcl::grasp_envelope::reference::sampleStatesExhaustive (const GraspEnvelopePrimitive& primitive,
                                                        const GripperModel& gripper,
                                                        const std::vector<Eigen::Vector3f>& points,
                                                        const std::vector<std::uint8_t>& is_target,
                                                        float contact_margin,
                                                        std::vector<GraspSampleState>& states)
{
  const float q_open = gripper.getOpeningMax ();
  states.assign (primitive.size (), GraspSampleState (q_open));
  // Cheap rejection first: the sphere around the gripper's bounds, then the finger sweep's bounds.
  const Eigen::AlignedBox3f all = gripper.boundingBox (contact_margin);
  const Eigen::Vector3f centre = all.center ();
  const float radius = 0.5f * all.diagonal ().norm ();
  Eigen::AlignedBox3f sweep;
  for (int side : {1, -1})
    for (int i = 0; i <= 256; ++i)
      for (const auto& c : gripper.fingerBox (side, q_open * i / 256.f).corners ())
        sweep.extend (c);
  sweep.min ().array () -= contact_margin + 0.01f;
  sweep.max ().array () += contact_margin + 0.01f;
  const OrientedBox palm = gripper.palmBox ();

  std::vector<Eigen::Vector3f> finite;
  std::vector<std::uint8_t> target;
  for (std::size_t i = 0; i < points.size (); ++i)
    if (points[i].allFinite ())
    {
      finite.push_back (points[i]);
      target.push_back (i < is_target.size () && is_target[i] ? 1 : 0);
    }
  std::vector<OpeningInterval> iv;
  for (std::size_t n = 0; n < states.size (); ++n)
  {
    const Eigen::Isometry3f pose = primitive.getPose () * primitive.samplePose (n);
    const Eigen::Isometry3f to_gripper = pose.inverse ();
    const Eigen::Vector3f c_map = pose * centre;
    GraspSampleState& s = states[n];
    for (std::size_t i = 0; i < finite.size (); ++i)
    {
      if ((finite[i] - c_map).squaredNorm () > radius * radius)
        continue;
      const Eigen::Vector3f g = to_gripper * finite[i];
      if (palm.contains (g))
        s.palm_collision = true;
      if (!sweep.contains (g))
        continue;
      if (target[i])
      {
        if (gripper.fingerCoverIntervals (g, 0.f, iv) > 0)
        {
          s.q_min = std::max (s.q_min, iv.back ().hi);
          // A negative margin (an inset) grants contact only to points that deep inside.
          if (contact_margin >= 0.f || gripper.fingerCoverIntervals (g, contact_margin, iv) > 0)
            s.target_contact = true;
        }
        else if (contact_margin > 0.f && !s.target_contact
                 && gripper.fingerCoverIntervals (g, contact_margin, iv) > 0)
          s.target_contact = true;
      }
      else if (gripper.fingerCoverIntervals (g, 0.f, iv) > 0)
        s.q_max = std::min (s.q_max, iv.front ().lo);
    }
  }
}

pcl::grasp_envelope::reference::SampleStateComparison
pcl::grasp_envelope::reference::compareSampleStates (const GraspEnvelopePrimitive& primitive,
                                                     const std::vector<GraspSampleState>& fast,
                                                     const std::vector<GraspSampleState>& exact,
                                                     float tolerance)
{
  if (fast.size () != exact.size () || fast.size () != primitive.size ())
    throw pcl::BadArgumentException ("compareSampleStates: " + std::to_string (fast.size ()) + " fast and "
                                       + std::to_string (exact.size ()) + " reference states for "
                                       + std::to_string (primitive.size ()) + " samples",
                                     __FILE__, __func__, __LINE__);
  SampleStateComparison c;
  c.samples = fast.size ();
  for (std::size_t n = 0; n < fast.size (); ++n)
  {
    const bool f = fast[n].valid (), e = exact[n].valid ();
    c.fast_valid += f;
    c.reference_valid += e;
    c.both_valid += f && e;
    if (f && !e)
    {
      if (c.false_valid++ == 0 && c.interval_escapes == 0)
      {
        const auto idx = primitive.gridIndex (n);
        std::ostringstream s;
        s << "sample (" << idx[0] << ", " << idx[1] << ", " << idx[2] << ") is valid in the fast pass ["
          << fast[n].q_min << ", " << fast[n].q_max << "] but not in the reference (palm "
          << exact[n].palm_collision << ", contact " << exact[n].target_contact << ", q [" << exact[n].q_min
          << ", " << exact[n].q_max << "])";
        c.first_problem = s.str ();
      }
    }
    else if (f && (fast[n].q_min < exact[n].q_min - tolerance || fast[n].q_max > exact[n].q_max + tolerance))
    {
      if (c.interval_escapes++ == 0 && c.false_valid == 0)
      {
        const auto idx = primitive.gridIndex (n);
        std::ostringstream s;
        s << "sample (" << idx[0] << ", " << idx[1] << ", " << idx[2] << "): fast [" << fast[n].q_min << ", "
          << fast[n].q_max << "] is not inside the reference [" << exact[n].q_min << ", " << exact[n].q_max
          << "]";
        c.first_problem = s.str ();
      }
    }
  }
  return c;
}

std::size_t
pcl::grasp_envelope::reference::verifyEnvelopes (const std::vector<GraspEnvelope>& envelopes,
                                                 const std::vector<GraspSampleState>& exact,
                                                 std::string* first_violation, float tolerance)
{
  std::size_t bad = 0;
  for (const auto& env : envelopes)
    for (const auto& m : env.samples)
    {
      const std::size_t n = env.primitive.linearIndex (m.index);
      const bool ok = n < exact.size () && exact[n].valid () && env.q_min >= exact[n].q_min - tolerance
                      && env.q_max <= exact[n].q_max + tolerance;
      if (!ok && bad++ == 0 && first_violation)
      {
        std::ostringstream s;
        s << "envelope " << env.rank << " member (" << m.index[0] << ", " << m.index[1] << ", " << m.index[2]
          << ") with [" << env.q_min << ", " << env.q_max << "] fails the reference check";
        if (n < exact.size ())
          s << " (palm " << exact[n].palm_collision << ", contact " << exact[n].target_contact << ", q ["
            << exact[n].q_min << ", " << exact[n].q_max << "])";
        *first_violation = s.str ();
      }
    }
  return bad;
}
