// GripperModel: presets, JSON IO, parameter hash, exact finger-cover intervals.
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

namespace
{

bool
coveredAt (const pcl::GripperModel& g, const Eigen::Vector3f& p, float q, float margin)
{
  return g.fingerBox (1, q).contains (p, margin) || g.fingerBox (-1, q).contains (p, margin);
}

bool
inIntervals (const std::vector<pcl::OpeningInterval>& v, float q, float tol)
{
  for (const auto& i : v)
    if (q >= i.lo - tol && q <= i.hi + tol)
      return true;
  return false;
}

} // namespace

TEST (GripperModel, PresetsAreValid)
{
  for (const auto& name : pcl::GripperModel::presetNames ())
  {
    pcl::GripperModel g;
    ASSERT_TRUE (pcl::GripperModel::fromPreset (name, g)) << name;
    std::string why;
    EXPECT_TRUE (g.isValid (&why)) << name << ": " << why;
    EXPECT_EQ (g.getName (), name);
  }
  pcl::GripperModel g;
  EXPECT_FALSE (pcl::GripperModel::fromPreset ("no_such_gripper", g));
}

TEST (GripperModel, FingertipsMeetOnTheApproachAxisWhenClosed)
{
  const pcl::GripperModel g = pcl::GripperModel::velvetFingers ();
  for (int side : {1, -1})
  {
    const pcl::OrientedBox b = g.fingerBox (side, 0.f);
    const Eigen::Vector3f tip = b.center + b.axes.col (1) * b.half_extents.y ();
    EXPECT_NEAR (tip.y (), 0.f, 1e-6f);
    EXPECT_GT (tip.z (), 0.f);
  }
}

TEST (GripperModel, ParallelJawOpensTo85mm)
{
  const pcl::GripperModel g = pcl::GripperModel::parallelJaw ();
  const pcl::OrientedBox b = g.fingerBox (1, g.getOpeningMax ());
  const Eigen::Vector3f tip = b.center + b.axes.col (1) * b.half_extents.y ();
  EXPECT_NEAR (2.f * tip.y (), 0.085f, 1e-5f);
}

TEST (GripperModel, JsonRoundTripKeepsGeometryAndHash)
{
  const pcl::GripperModel g = pcl::GripperModel::parallelJaw ();
  pcl::GripperModel back = pcl::GripperModel::velvetFingers ();
  ASSERT_TRUE (back.fromJson (g.toJson ())) << back.getLastError ();
  EXPECT_EQ (back.getName (), "parallel_jaw");
  EXPECT_EQ (back.parameterHash (), g.parameterHash ());
  EXPECT_EQ (back.signature (), g.signature ());

  const auto path = std::filesystem::temp_directory_path () / "pcl_ge_gripper_test.json";
  ASSERT_TRUE (g.save (path.string ()));
  pcl::GripperModel loaded;
  ASSERT_TRUE (loaded.loadPresetOrFile (path.string ())) << loaded.getLastError ();
  EXPECT_EQ (loaded.parameterHash (), g.parameterHash ());
  pcl::GripperModel direct;
  ASSERT_TRUE (direct.load (path.string ())) << direct.getLastError ();
  EXPECT_EQ (direct.parameterHash (), g.parameterHash ());
  ASSERT_TRUE (direct.loadPresetOrFile ("velvet_fingers"));
  EXPECT_EQ (direct.parameterHash (), pcl::GripperModel::velvetFingers ().parameterHash ());
  std::filesystem::remove (path);
}

TEST (GripperModel, HashDiffersForOtherGeometry)
{
  pcl::GripperModel a = pcl::GripperModel::velvetFingers ();
  pcl::GripperModel b = a;
  b.setOpeningMax (a.getOpeningMax () + 0.01f);
  EXPECT_NE (a.parameterHash (), b.parameterHash ());
  b = a;
  b.setName ("renamed");
  EXPECT_EQ (a.parameterHash (), b.parameterHash ());
  EXPECT_NE (pcl::GripperModel::velvetFingers ().parameterHash (),
             pcl::GripperModel::parallelJaw ().parameterHash ());
}

TEST (GripperModel, RejectsBadJson)
{
  pcl::GripperModel g = pcl::GripperModel::parallelJaw ();
  const std::string& why = g.getLastError ();
  EXPECT_FALSE (g.fromJson ("{not json"));
  EXPECT_NE (why.find ("parse"), std::string::npos) << why;
  EXPECT_FALSE (g.fromJson ("{\"palm\": {}, \"finger\": {}}"));
  EXPECT_NE (why.find ("palm.center"), std::string::npos) << why;
  {
    std::string text = pcl::GripperModel::velvetFingers ().toJson ();
    const auto pos = text.find ("\"length\": 0.11");
    ASSERT_NE (pos, std::string::npos) << text;
    text.replace (pos, 14, "\"length\": -0.1");
    EXPECT_FALSE (g.fromJson (text));
    EXPECT_NE (why.find ("length"), std::string::npos) << why;
  }
  EXPECT_FALSE (g.loadPresetOrFile ("/no/such/file.json"));
  EXPECT_NE (why.find ("velvet_fingers"), std::string::npos) << why;
  EXPECT_FALSE (g.load ("/no/such/file.json"));
  EXPECT_NE (why.find ("cannot read"), std::string::npos) << why;
  // Every failure left the gripper as it was.
  EXPECT_EQ (g.parameterHash (), pcl::GripperModel::parallelJaw ().parameterHash ());
}

TEST (GripperModel, CoverIntervalsMatchDenseOpeningScan)
{
  const unsigned seed = 20261213;
  std::mt19937 rng (seed);
  for (const auto& g : {pcl::GripperModel::velvetFingers (), pcl::GripperModel::parallelJaw ()})
  {
    const Eigen::AlignedBox3f box = g.boundingBox (0.02f);
    std::uniform_real_distribution<float> ux (box.min ().x (), box.max ().x ());
    std::uniform_real_distribution<float> uy (box.min ().y (), box.max ().y ());
    std::uniform_real_distribution<float> uz (0.f, box.max ().z ());
    std::vector<pcl::OpeningInterval> iv;
    const int steps = 2000;
    int covered_points = 0;
    for (int n = 0; n < 3000; ++n)
    {
      const Eigen::Vector3f p (ux (rng), uy (rng), uz (rng));
      // Grown, exact and shrunk (a contact inset) boxes.
      const float margin = (n % 3 == 0) ? 0.005f : (n % 3 == 1 ? -0.004f : 0.f);
      g.fingerCoverIntervals (p, margin, iv);
      covered_points += iv.empty () ? 0 : 1;
      for (int i = 0; i <= steps; ++i)
      {
        const float q = g.getOpeningMax () * i / steps;
        const bool dense = coveredAt (g, p, q, margin);
        // Tolerances absorb float rounding at interval ends only.
        if (dense)
          ASSERT_TRUE (inIntervals (iv, q, 1e-4f))
            << g.getName () << " seed " << seed << " point " << p.transpose () << " q " << q;
        else if (inIntervals (iv, q, -1e-3f))
          ADD_FAILURE () << g.getName () << " seed " << seed << " point " << p.transpose () << " q " << q
                         << " is inside an interval but not covered";
      }
    }
    EXPECT_GT (covered_points, 100) << g.getName ();
  }
}

TEST (GripperModel, BoundingBoxContainsSweepAndPalm)
{
  const pcl::GripperModel g = pcl::GripperModel::velvetFingers ();
  const Eigen::AlignedBox3f box = g.boundingBox ();
  for (const auto& c : g.palmBox ().corners ())
    EXPECT_TRUE (box.contains (c));
  for (int i = 0; i <= 1000; ++i)
    for (int side : {1, -1})
      for (const auto& c : g.fingerBox (side, g.getOpeningMax () * i / 1000.f).corners ())
        EXPECT_TRUE (box.contains (c)) << c.transpose ();
}

TEST (GripperModel, TcpFlangeAndKinematicsRoundTripAndOldFilesLoad)
{
  pcl::GripperModel g = pcl::GripperModel::parallelJaw ();
  Eigen::Isometry3f flange = Eigen::Isometry3f::Identity ();
  flange.translation () = Eigen::Vector3f (0.f, 0.f, -0.12f);
  flange.linear () = Eigen::AngleAxisf (float (M_PI) / 4.f, Eigen::Vector3f::UnitZ ()).toRotationMatrix ();
  g.setFlange ("tool0", flange);
  pcl::GripperModel back;
  ASSERT_TRUE (back.fromJson (g.toJson ())) << back.getLastError ();
  EXPECT_EQ (back.getKinematics (), pcl::GripperModel::Kinematics::PARALLEL_JAW);
  EXPECT_EQ (back.getFlangeName (), "tool0");
  EXPECT_TRUE (back.getFlangePose ().isApprox (flange, 1e-6f));
  EXPECT_TRUE (back.getTcpPose ().isApprox (g.getTcpPose (), 1e-6f));
  // the hand description is not geometry: collision maps stay valid
  EXPECT_EQ (back.parameterHash (), pcl::GripperModel::parallelJaw ().parameterHash ());

  // a file written before the hand description existed
  const std::string old_file
    = R"({"name": "old", "palm": {"center": [0, 0, -0.04], "size": [0.09, 0.09, 0.08]},
    "finger": {"base": [0, 0.035, 0], "length": 0.11, "width": 0.04, "thickness": 0.025}, "q_open": 1.0})";
  pcl::GripperModel old;
  ASSERT_TRUE (old.fromJson (old_file)) << old.getLastError ();
  EXPECT_EQ (old.getKinematics (), pcl::GripperModel::Kinematics::ROTATING_FINGERS);
  EXPECT_TRUE (old.getTcpPose ().isApprox (Eigen::Isometry3f::Identity ()));
  EXPECT_EQ (old.getFlangeName (), "flange");
  EXPECT_NEAR (old.getFlangePose ().translation ().z (), -0.08f, 1e-6f); // the palm's back face

  for (const std::string bad :
       {R"("kinematics": "wheels")", R"("tcp": [0, 0, 0.1])", R"("tcp": [0, 0, 0.1, 0, 0, 0, 0])",
        R"("flange": {"pose": [0, 0, 0, 0, 0, 0, 1]})"})
  {
    std::string text = old_file;
    text.insert (1, bad + ", ");
    pcl::GripperModel h;
    EXPECT_FALSE (h.fromJson (text)) << bad;
    EXPECT_NE (h.getLastError ().find ("gripper JSON"), std::string::npos) << h.getLastError ();
  }
}

TEST (GripperModel, FingerCoverHullBoundContainsTheExactHull)
{
  // The closed-form bound against the exact cover intervals (circle–rectangle crossings) at
  // random points around the finger sweep, for both presets and margins from 0 to a cell's half
  // diagonal: it must contain the exact hull and be no wider than its stated 1e-5 rad slack.
  std::mt19937 rng (7);
  std::uniform_real_distribution<float> unit (-1.f, 1.f), margin_of (0.f, 0.009f);
  for (const pcl::GripperModel& g : {pcl::GripperModel::velvetFingers (), pcl::GripperModel::parallelJaw ()})
  {
    const float reach = g.getFingerBaseOffset () + g.getFingerLength () + g.getFingerThickness ();
    std::size_t covered = 0;
    for (int n = 0; n < 20000; ++n)
    {
      const Eigen::Vector3f p (0.6f * g.getFingerWidth () * unit (rng), reach * unit (rng),
                               0.5f * reach * (unit (rng) + 1.f) - 0.02f);
      const float m = n % 5 == 0 ? 0.f : margin_of (rng);
      pcl::OpeningInterval exact, bound;
      const bool e = g.fingerCoverHull (p, m, exact);
      const bool b = g.fingerCoverHullBound (p, m, bound);
      ASSERT_EQ (e, b) << "point " << p.transpose () << " margin " << m;
      if (!e)
        continue;
      ++covered;
      EXPECT_LE (bound.lo, exact.lo) << p.transpose () << " margin " << m;
      EXPECT_GE (bound.hi, exact.hi) << p.transpose () << " margin " << m;
      EXPECT_LE (exact.lo - bound.lo, 2e-5f);
      EXPECT_LE (bound.hi - exact.hi, 2e-5f);
    }
    EXPECT_GT (covered, 2000u) << "the points must often fall into the sweep, or the test proves little";
  }
  pcl::OpeningInterval h;
  EXPECT_FALSE (
    pcl::GripperModel::velvetFingers ().fingerCoverHullBound (Eigen::Vector3f (0.f, 0.2f, 0.f), -0.001f, h))
    << "negative margins are not its job";
}
