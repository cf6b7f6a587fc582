#include "support/sequence_oracle.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <algorithm>
#include <cmath>

namespace pcl_ge_test
{

float
OracleFrame::depthAt (int u, int v) const
{
  if (u < 0 || v < 0 || u >= width || v >= height)
    return 0.f;
  const std::uint16_t raw = depth[static_cast<std::size_t> (v) * width + u];
  return (raw == 0 || raw == 65535) ? 0.f : static_cast<float> (raw) / depth_scale;
}

namespace
{

// The frame's points within `radius` of `centre`, every `stride` pixels, in its pose.
void
framePoints (const OracleFrame& f, const Eigen::Isometry3f& pose, const Eigen::Vector3f& centre, float radius,
             int stride, std::vector<Eigen::Vector3f>& out)
{
  for (int v = 0; v < f.height; v += stride)
    for (int u = 0; u < f.width; u += stride)
    {
      const float z = f.depthAt (u, v);
      if (!(z > 0.f))
        continue;
      const Eigen::Vector3f p = pose * Eigen::Vector3f ((u - f.cx) * z / f.fx, (v - f.cy) * z / f.fy, z);
      if ((p - centre).squaredNorm () < radius * radius)
        out.push_back (p);
    }
}

pcl::PointCloud<pcl::PointXYZ>::Ptr
toCloud (const std::vector<Eigen::Vector3f>& points)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr c (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : points)
    c->push_back (pcl::PointXYZ (p.x (), p.y (), p.z ()));
  return c;
}

} // namespace

std::size_t
SequenceOracle::prepare (const Eigen::Vector3f& centre, float radius, float max_fitness, int stride)
{
  std::vector<Eigen::Vector3f> reference;
  for (const auto& f : frames_)
    if (f.used)
      framePoints (f, f.pose, centre, radius, 2, reference);
  const auto target = toCloud (reference);
  accepted_.assign (frames_.size (), 0);
  tolerance_.assign (frames_.size (), 0.f);
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < frames_.size (); ++i)
  {
    OracleFrame& f = frames_[i];
    if (!f.used)
    {
      std::vector<Eigen::Vector3f> own;
      framePoints (f, f.pose, centre, radius, 4, own);
      if (own.size () < 200 || target->empty ())
      {
        rejected_.push_back (f.id);
        continue;
      }
      pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
      icp.setInputSource (toCloud (own));
      icp.setInputTarget (target);
      icp.setMaxCorrespondenceDistance (0.05);
      icp.setMaximumIterations (40);
      icp.setTransformationEpsilon (1e-8);
      pcl::PointCloud<pcl::PointXYZ> aligned;
      icp.align (aligned);
      if (!icp.hasConverged () || icp.getFitnessScore (0.02) > max_fitness)
      {
        rejected_.push_back (f.id);
        continue;
      }
      const Eigen::Isometry3f correction (icp.getFinalTransformation ());
      tolerance_[i] = std::sqrt (static_cast<float> (icp.getFitnessScore (0.02)));
      largest_shift_ = std::max (largest_shift_, (correction * centre - centre).norm ());
      f.pose = correction * f.pose;
    }
    accepted_[i] = 1;
    ++accepted;
    framePoints (f, f.pose, centre, radius, stride, points_);
    point_frame_.resize (points_.size (), static_cast<int> (i));
  }
  return accepted;
}

bool
SequenceOracle::isArtefact (const Eigen::Vector3f& p, int own, int* through_out, int* confirm_out) const
{
  int through = 0, confirm = 0;
  for (std::size_t i = 0; i < frames_.size (); ++i)
  {
    if (!accepted_[i] || static_cast<int> (i) == own)
      continue;
    const OracleFrame& f = frames_[i];
    const Eigen::Vector3f c = f.pose.inverse () * p;
    if (!(c.z () > 0.3f))
      continue;
    const int u = static_cast<int> (std::lround (f.fx * c.x () / c.z () + f.cx));
    const int v = static_cast<int> (std::lround (f.fy * c.y () / c.z () + f.cy));
    if (u < 1 || v < 1 || u >= f.width - 1 || v >= f.height - 1)
      continue;
    const float d0 = f.depthAt (u, v);
    if (d0 > 0.f && std::abs (d0 - c.z ()) < 0.01f)
    {
      ++confirm;
      continue;
    }
    bool all = true;
    for (int dv = -1; dv <= 1 && all; ++dv)
      for (int du = -1; du <= 1 && all; ++du)
        all = f.depthAt (u + du, v + dv) > c.z () + 0.02f;
    through += all ? 1 : 0;
  }
  if (through_out)
    *through_out = through;
  if (confirm_out)
    *confirm_out = confirm;
  return through >= 10 && through >= 3 * confirm;
}

SequenceVerdict
SequenceOracle::check (const OracleGripper& g, const Eigen::Isometry3f& gripper_to_map, float q_min,
                       float q_max, const std::function<bool (const Eigen::Vector3f&)>& is_target) const
{
  SequenceVerdict out;
  const Eigen::Isometry3f to_gripper = gripper_to_map.inverse ();
  const float reach = g.palm_size.norm () + g.palm_center.norm () + g.finger_base + g.finger_length
                      + g.finger_thickness + g.finger_width;
  constexpr float kStep = 0.005f;
  // The points near the gripper, in its frame, with their consensus verdict when they matter.
  std::vector<Eigen::Vector3f> near;
  std::vector<std::size_t> index;
  // A finger at any opening stays within L + t/2 of its base and within w/2 of x = 0.
  const float swing = g.finger_length + 0.5f * g.finger_thickness;
  for (std::size_t n = 0; n < points_.size (); ++n)
  {
    const Eigen::Vector3f p = to_gripper * points_[n];
    if (!(p.norm () <= reach))
      continue;
    const bool by_fingers = std::abs (p.x ()) <= 0.5f * g.finger_width
                            && (Eigen::Vector2f (p.y () - g.finger_base, p.z ()).norm () <= swing
                                || Eigen::Vector2f (p.y () + g.finger_base, p.z ()).norm () <= swing);
    if (by_fingers || palmHolds (g, p))
    {
      near.push_back (p);
      index.push_back (n);
    }
  }
  std::vector<int> artefact (near.size (), -1); // -1 not judged yet, 0 surface, 1 artefact
  const auto surface = [&] (std::size_t i)
  {
    if (artefact[i] < 0)
      artefact[i] = isArtefact (points_[index[i]], point_frame_[index[i]]) ? 1 : 0;
    return artefact[i] == 0;
  };
  for (std::size_t i = 0; i < near.size (); ++i)
  {
    const float tol = -tolerance_[point_frame_[index[i]]];
    const bool in_palm = palmHolds (g, near[i], tol);
    bool inside = in_palm;
    for (float q = q_min; !inside && q <= q_max + 1e-6f; q += kStep)
      inside = fingersHold (g, std::min (q, q_max), near[i], tol);
    if (!inside)
      continue;
    ++out.raw_hits;
    if (surface (i))
    {
      ++out.hits;
      if (out.first_frame < 0)
      {
        out.first_frame = frames_[point_frame_[index[i]]].id;
        out.first_hit = points_[index[i]];
        out.first_in_palm = in_palm;
      }
    }
    else
      ++out.artefacts;
  }
  // Closing from q_max: the first surface point a finger meets.
  for (float q = q_max; q >= 0.f; q -= kStep)
  {
    bool target = false, other = false;
    for (std::size_t i = 0; i < near.size (); ++i)
      if (fingersHold (g, q, near[i]) && surface (i))
      {
        const bool t = is_target (points_[index[i]]);
        (t ? target : other) = true;
        if (!t || out.met_frame < 0)
        {
          out.met_frame = frames_[point_frame_[index[i]]].id;
          out.met = points_[index[i]];
        }
      }
    if (target || other)
    {
      out.contact = target && !other;
      break;
    }
  }
  return out;
}

} // namespace pcl_ge_test
