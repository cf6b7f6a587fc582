// GraspEnvelopeSet: the envelope JSON of docs/envelope_json.md, written, read back and validated.
#include <pcl_grasp_envelope/envelope/grasp_envelope_fitting.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_set.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

using pcl::GraspEnvelope;
using pcl::GraspEnvelopeFitting;
using pcl::GraspEnvelopePrimitive;
using pcl::GraspEnvelopeSet;
using pcl::GraspSampleState;
using pcl::parsePrimitiveShape;
using pcl::PrimitiveShape;
using json = nlohmann::json;

namespace
{

// A set from the fitting: a block crossing the α border and a few smaller ones.
GraspEnvelopeSet
exampleSet (PrimitiveShape type = PrimitiveShape::CYLINDER)
{
  GraspEnvelopePrimitive p (type);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ()
    = Eigen::AngleAxisf (0.4f, Eigen::Vector3f (0.2f, 1.f, 0.3f).normalized ()).toRotationMatrix ();
  pose.translation () = Eigen::Vector3f (0.8f, -0.25f, 0.7f);
  p.setPose (pose);
  std::vector<GraspSampleState> states (p.size (), GraspSampleState (1.f));
  std::mt19937 rng (9);
  std::uniform_real_distribution<float> u (0.f, 1.f);
  for (std::size_t l = 0; l < p.size (); ++l)
  {
    const auto idx = p.gridIndex (l);
    const bool block = (idx[1] >= 95 || idx[1] < 12) && idx[0] >= 3 && idx[0] < 11;
    states[l].target_contact = block || u (rng) < 0.3f;
    states[l].q_min = 0.1f + 0.1f * u (rng);
    states[l].q_max = 0.7f + 0.2f * u (rng);
  }
  GraspEnvelopeFitting fitting;
  fitting.setPrimitive (p);
  fitting.setSampleStates (states);
  fitting.setMaxEnvelopes (3);
  GraspEnvelopeSet set;
  fitting.compute (set.envelopes);
  set.primitive = p;
  set.gripper = pcl::GripperModel::velvetFingers ();
  set.map_resolution = 0.005f;
  set.timing_ms.collision = 0.8;
  set.timing_ms.box_search = 0.05;
  set.timing_ms.total = 0.9;
  return set;
}

void
expectSameSet (const GraspEnvelopeSet& a, const GraspEnvelopeSet& b)
{
  EXPECT_EQ (a.primitive.getParameterSignature (), b.primitive.getParameterSignature ());
  EXPECT_TRUE (a.primitive.getPose ().isApprox (b.primitive.getPose (), 1e-6f));
  EXPECT_EQ (a.gripper.signature (), b.gripper.signature ());
  EXPECT_EQ (a.gripper.getName (), b.gripper.getName ());
  EXPECT_EQ (a.map_resolution, b.map_resolution);
  EXPECT_EQ (a.timing_ms.total, b.timing_ms.total);
  EXPECT_EQ (a.no_envelope_reason, b.no_envelope_reason);
  ASSERT_EQ (a.envelopes.size (), b.envelopes.size ());
  for (std::size_t n = 0; n < a.envelopes.size (); ++n)
  {
    const GraspEnvelope &x = a.envelopes[n], &y = b.envelopes[n];
    EXPECT_EQ (x.rank, y.rank);
    EXPECT_EQ (x.index_box, y.index_box);
    EXPECT_EQ (x.quality, y.quality);
    EXPECT_EQ (x.q_min, y.q_min);
    EXPECT_EQ (x.q_max, y.q_max);
    EXPECT_EQ (x.parameter_bounds, y.parameter_bounds);
    ASSERT_EQ (x.samples.size (), y.samples.size ());
    for (std::size_t s = 0; s < x.samples.size (); ++s)
    {
      EXPECT_EQ (x.samples[s].index, y.samples[s].index);
      EXPECT_TRUE (x.samples[s].pose.isApprox (y.samples[s].pose, 1e-6f));
      EXPECT_EQ (x.samples[s].q_min, y.samples[s].q_min);
      EXPECT_EQ (x.samples[s].q_max, y.samples[s].q_max);
    }
    ASSERT_EQ (x.constraints.size (), y.constraints.size ());
    for (std::size_t c = 0; c < x.constraints.size (); ++c)
    {
      const auto &cx = x.constraints[c], &cy = y.constraints[c];
      // Only the fields the type uses are written (CartesianConstraint's documentation).
      using T = pcl::CartesianConstraint::Type;
      const char* name = pcl::CartesianConstraint::typeName (cx.type);
      EXPECT_EQ (cx.type, cy.type);
      EXPECT_EQ (cx.upper, cy.upper) << name;
      if (cx.type != T::DISTANCE_TO_POINT)
        EXPECT_TRUE (cx.direction.isApprox (cy.direction, 1e-6f))
          << name << ": " << cx.direction.transpose () << " vs " << cy.direction.transpose ();
      if (cx.type == T::ANGULAR_SECTOR)
        EXPECT_TRUE (cx.reference.isApprox (cy.reference, 1e-6f)) << name;
      if (cx.type != T::PLANE && cx.type != T::APPROACH_CONE)
      {
        EXPECT_EQ (cx.lower, cy.lower) << name;
        EXPECT_TRUE (cx.point.isApprox (cy.point, 1e-6f)) << name;
      }
    }
  }
}

// Same structure, keys and strings; numbers within 1e-6 (absolute). Stops at the first
// difference so that a failure prints one line, not two documents.
bool
expectSameJson (const json& a, const json& b, const std::string& where)
{
  if (a.is_number () && b.is_number ())
  {
    const bool same = std::abs (a.get<double> () - b.get<double> ()) <= 1e-6;
    EXPECT_TRUE (same) << where << ": " << a << " vs " << b;
    return same;
  }
  if (a.type () != b.type () || a.size () != b.size ())
  {
    ADD_FAILURE () << where << ": different types or sizes";
    return false;
  }
  if (a.is_object ())
  {
    for (auto it = a.begin (); it != a.end (); ++it)
      if (!b.contains (it.key ()))
      {
        ADD_FAILURE () << where << "." << it.key () << " is missing";
        return false;
      }
      else if (!expectSameJson (it.value (), b[it.key ()], where + "." + it.key ()))
        return false;
    return true;
  }
  if (a.is_array ())
  {
    for (std::size_t n = 0; n < a.size (); ++n)
      if (!expectSameJson (a[n], b[n], where + "[" + std::to_string (n) + "]"))
        return false;
    return true;
  }
  const bool same = a == b;
  EXPECT_TRUE (same) << where << ": " << a << " vs " << b;
  return same;
}

} // namespace

TEST (GraspEnvelopeSet, RoundTripKeepsEverything)
{
  for (auto type : {PrimitiveShape::CYLINDER, PrimitiveShape::SPHERE})
  {
    const GraspEnvelopeSet set = exampleSet (type);
    ASSERT_EQ (set.envelopes.size (), 3u);
    const std::string text = set.toJson ();
    GraspEnvelopeSet back;
    ASSERT_TRUE (back.fromJson (text)) << back.getLastError ();
    expectSameSet (set, back);
    // The read envelope works like the original.
    const auto& e = back.envelopes[0];
    for (const auto& m : e.samples)
      EXPECT_TRUE (e.contains (m.pose, 0.5f * (e.q_min + e.q_max)));
    // Writing what was read gives the same document, up to float rounding of the poses
    // (quaternion → rotation matrix → quaternion).
    expectSameJson (json::parse (text), json::parse (back.toJson ()), "");
    GraspEnvelopeSet again;
    ASSERT_TRUE (again.fromJson (back.toJson ())) << again.getLastError ();
    expectSameSet (back, again);
  }
}

TEST (GraspEnvelopeSet, DocumentHasTheDesignFields)
{
  const GraspEnvelopeSet set = exampleSet ();
  const json j = json::parse (set.toJson ());
  EXPECT_EQ (j["format"], "pcl_grasp_envelope/1");
  EXPECT_EQ (j["frame"], "map");
  EXPECT_EQ (j["primitive"]["type"], "cylinder");
  EXPECT_EQ (j["primitive"]["pose"].size (), 7u);
  EXPECT_EQ (j["primitive"]["axes"][0]["name"], "d");
  EXPECT_EQ (j["primitive"]["axes"][0]["min"], 0.1); // written in shortest form
  EXPECT_EQ (j["primitive"]["axes"][1]["samples"], 100);
  EXPECT_EQ (j["primitive"]["axes"][1]["wrap"], true);
  EXPECT_EQ (j["gripper"]["name"], "velvet_fingers");
  EXPECT_EQ (j["gripper"]["palm"]["center"].size (), 3u);
  EXPECT_EQ (j["gripper"]["palm"]["size"].size (), 3u);
  for (const char* key : {"base", "length", "width", "thickness"})
    EXPECT_TRUE (j["gripper"]["finger"].contains (key)) << key;
  EXPECT_TRUE (j["gripper"]["q_open"].is_number ());
  EXPECT_EQ (j["map_resolution"], 0.005);
  const json& e = j["envelopes"][0];
  EXPECT_EQ (e["rank"], 0);
  EXPECT_GT (e["quality"].get<int> (), 100);
  // The block crosses the α border: hi < lo, and the α bounds run from ~5.97 to ~0.69.
  EXPECT_LT (e["index_box"]["hi"][1].get<int> (), e["index_box"]["lo"][1].get<int> ());
  EXPECT_LT (e["bounds"]["alpha"][1].get<double> (), e["bounds"]["alpha"][0].get<double> ());
  EXPECT_LT (e["q_min"].get<double> (), e["q_max"].get<double> ());
  EXPECT_EQ (e["samples"].size (), e["quality"].get<std::size_t> ());
  EXPECT_EQ (e["samples"][0]["pose"].size (), 7u);
  bool has_cone = false;
  for (const auto& c : e["constraints"])
  {
    EXPECT_TRUE (c.contains ("type"));
    EXPECT_TRUE (c.contains ("applies_to"));
    has_cone |= c["type"] == "approach_cone" && c["applies_to"] == "approach_axis";
  }
  EXPECT_TRUE (has_cone);
  for (const char* key : {"collision", "box_search", "total"})
    EXPECT_TRUE (j["timing_ms"][key].is_number ()) << key;
  EXPECT_FALSE (j.contains ("reason"));
  // Without the member lists.
  const json light = json::parse (set.toJson (-1, false));
  EXPECT_TRUE (light["envelopes"][0]["samples"].empty ());
  GraspEnvelopeSet back;
  EXPECT_TRUE (back.fromJson (light.dump ())) << back.getLastError ();
  EXPECT_TRUE (back.envelopes[0].samples.empty ());
}

TEST (GraspEnvelopeSet, EmptyResultKeepsItsReason)
{
  GraspEnvelopeSet set;
  set.no_envelope_reason = "no valid sample among 10500";
  EXPECT_EQ (json::parse (set.toJson ())["reason"], set.no_envelope_reason);
  GraspEnvelopeSet back;
  ASSERT_TRUE (back.fromJson (set.toJson ())) << back.getLastError ();
  EXPECT_TRUE (back.envelopes.empty ());
  EXPECT_EQ (back.no_envelope_reason, set.no_envelope_reason);
}

TEST (GraspEnvelopeSet, ProposedViewRoundTripsAndIsValidated)
{
  GraspEnvelopeSet set;
  set.no_envelope_reason = "no valid sample";
  set.next_view.available = true;
  set.next_view.found = true;
  set.next_view.camera_to_map = Eigen::Translation3f (0.1f, -0.2f, 1.3f)
                                * Eigen::AngleAxisf (0.7f, Eigen::Vector3f (1, 2, 3).normalized ());
  set.next_view.distance = 0.9f;
  set.next_view.observed_cells = 17;
  set.next_view.blocking_cells = 40;
  set.next_view.unknown_occludes = false;
  const json doc = json::parse (set.toJson ());
  ASSERT_TRUE (doc.contains ("next_best_view"));
  EXPECT_EQ (doc["next_best_view"]["frame"], "map");
  EXPECT_EQ (doc["next_best_view"]["pose"].size (), 7u);
  EXPECT_EQ (doc["next_best_view"]["unknown_visibility"], "transparent");
  GraspEnvelopeSet back;
  ASSERT_TRUE (back.fromJson (set.toJson ())) << back.getLastError ();
  EXPECT_TRUE (back.next_view.available && back.next_view.found);
  EXPECT_TRUE (back.next_view.camera_to_map.isApprox (set.next_view.camera_to_map, 1e-5f));
  EXPECT_EQ (back.next_view.observed_cells, 17u);
  EXPECT_EQ (back.next_view.blocking_cells, 40u);
  EXPECT_FALSE (back.next_view.unknown_occludes);
  // Without a planned view the key is absent.
  EXPECT_FALSE (json::parse (GraspEnvelopeSet ().toJson ()).contains ("next_best_view"));
  // A found view needs a rigid pose; "found" must be a bool.
  json bad = doc;
  bad["next_best_view"]["pose"] = {0, 0, 0, 0, 0, 0, 0};
  EXPECT_FALSE (back.fromJson (bad.dump ()));
  EXPECT_NE (back.getLastError ().find ("next_best_view.pose"), std::string::npos) << back.getLastError ();
  bad = doc;
  bad["next_best_view"]["found"] = "yes";
  EXPECT_FALSE (back.fromJson (bad.dump ()));
  EXPECT_NE (back.getLastError ().find ("next_best_view.found"), std::string::npos) << back.getLastError ();
}

TEST (GraspEnvelopeSet, DiagnosisKeepsTheContactInset)
{
  GraspEnvelopeSet set = exampleSet ();
  set.diagnosis.available = true;
  set.diagnosis.samples = 10500;
  set.diagnosis.valid = 12;
  set.diagnosis.contact_inset = 0.006f;
  const json doc = json::parse (set.toJson ());
  EXPECT_DOUBLE_EQ (doc["diagnosis"]["contact_inset"].get<double> (), static_cast<double> (0.006f));
  GraspEnvelopeSet back;
  ASSERT_TRUE (back.fromJson (doc.dump ())) << back.getLastError ();
  EXPECT_TRUE (back.diagnosis.available);
  EXPECT_EQ (back.diagnosis.contact_inset, 0.006f);
  EXPECT_EQ (back.diagnosis.valid, 12u);
  // Files written before the field existed still load (inset 0: not recorded).
  json old = doc;
  old["diagnosis"].erase ("contact_inset");
  ASSERT_TRUE (back.fromJson (old.dump ())) << back.getLastError ();
  EXPECT_EQ (back.diagnosis.contact_inset, 0.f);
  for (const json bad : {json (-0.001), json ("3 mm")})
  {
    json j = doc;
    j["diagnosis"]["contact_inset"] = bad;
    EXPECT_FALSE (back.fromJson (j.dump ())) << bad;
    EXPECT_NE (back.getLastError ().find ("diagnosis.contact_inset"), std::string::npos)
      << back.getLastError ();
  }
}

TEST (GraspEnvelopeSet, ReaderRejectsBadDocumentsNamingTheProblem)
{
  const std::string good = exampleSet ().toJson ();
  struct Case
  {
    const char* expected; // a part of the message
    std::function<void (json&)> edit;
  };
  const std::vector<Case> cases = {
    {"\"format\" is \"pcl_grasp_envelope/2\"", [] (json& j) { j["format"] = "pcl_grasp_envelope/2"; }},
    {"\"frame\"", [] (json& j) { j["frame"] = "camera"; }},
    {"\"primitive.type\" is \"cone\"", [] (json& j) { j["primitive"]["type"] = "cone"; }},
    {"0 samples", [] (json& j) { j["primitive"]["axes"][2]["samples"] = 0; }},
    {"min 0.3 > max 0.1",
     [] (json& j)
     {
       j["primitive"]["axes"][0]["min"] = 0.3;
       j["primitive"]["axes"][0]["max"] = 0.1;
     }},
    {"named 'alpha'", [] (json& j) { j["primitive"]["axes"][1]["name"] = "phi"; }},
    {"quaternion", [] (json& j) { j["primitive"]["pose"][6] = 3.0; }},
    {"\"primitive.pose\" must have 7", [] (json& j) { j["primitive"]["pose"].erase (0); }},
    {"\"gripper\"", [] (json& j) { j["gripper"].erase ("palm"); }},
    {"\"map_resolution\" is negative", [] (json& j) { j["map_resolution"] = -0.01; }},
    {"\"map_resolution\" is missing", [] (json& j) { j.erase ("map_resolution"); }},
    {"outside the grid along 'h'", [] (json& j) { j["envelopes"][0]["index_box"]["hi"][2] = 7; }},
    {"hi < lo along 'd'",
     [] (json& j)
     {
       j["envelopes"][0]["index_box"]["lo"][0] = 5;
       j["envelopes"][0]["index_box"]["hi"][0] = 2;
     }},
    {"\"envelopes[0].bounds.d\"", [] (json& j) { j["envelopes"][0]["bounds"]["d"][0] = 0.11; }},
    {"q_min", [] (json& j) { j["envelopes"][1]["q_min"] = 2.0; }},
    {"exceeds the box volume", [] (json& j) { j["envelopes"][2]["quality"] = 100000; }},
    {"lists", [] (json& j) { j["envelopes"][0]["samples"].erase (3); }},
    {"not inside the envelope's index box",
     [] (json& j) {
       j["envelopes"][0]["samples"][0]["index"] = {0, 50, 0};
     }},
    {"listed twice",
     [] (json& j) { j["envelopes"][0]["samples"][1]["index"] = j["envelopes"][0]["samples"][0]["index"]; }},
    {"not the primitive's sample pose", [] (json& j) { j["envelopes"][0]["samples"][0]["pose"][0] = 5.0; }},
    {"does not contain the envelope's", [] (json& j)
     { j["envelopes"][0]["samples"][0]["q_max"] = j["envelopes"][0]["q_max"].get<double> () - 0.01; }},
    {"\"envelopes[0].constraints[0].type\" is unknown",
     [] (json& j) { j["envelopes"][0]["constraints"][0]["type"] = "torus"; }},
    {"unit vector",
     [] (json& j)
     {
       for (auto& c : j["envelopes"][0]["constraints"])
         if (c["type"] == "plane")
           c["normal"] = {0.0, 0.0, 2.0};
     }},
    {"\"timing_ms\" has a negative", [] (json& j) { j["timing_ms"]["total"] = -1.0; }},
    {"\"envelopes[1].rank\" is missing", [] (json& j) { j["envelopes"][1].erase ("rank"); }},
    {"\"envelopes[1].rank\" is 0, expected 1", [] (json& j) { j["envelopes"][1]["rank"] = 0; }},
    {"outside the gripper's openings", [] (json& j) { j["envelopes"][0]["q_max"] = 1.5; }},
    {"\"envelopes[0].samples[2].\" has an opening interval outside",
     [] (json& j) { j["envelopes"][0]["samples"][2]["q_min"] = -0.2; }},
    // Mismatches between the parts of a document: envelopes of another primitive pose, grid
    // or gripper.
    {"\"envelopes[0].samples[0].pose\" is not the primitive's sample pose",
     [] (json& j) { j["primitive"]["pose"][2] = j["primitive"]["pose"][2].get<double> () + 0.05; }},
    {"\"envelopes[0].bounds.d\"", [] (json& j) { j["primitive"]["axes"][0]["max"] = 0.35; }},
    {"outside the grid along 'd'", [] (json& j) { j["primitive"]["axes"][0]["samples"] = 10; }},
    {"outside the gripper's openings", [] (json& j) { j["gripper"]["q_open"] = 0.5; }},
    {"hi < lo along 'alpha', which does not wrap",
     [] (json& j)
     {
       j["primitive"]["axes"][1]["wrap"] = false;
       j["primitive"]["axes"][1]["max"] = 6.0;
     }},
    {"\"envelopes[0].samples[0].pose\": the quaternion",
     [] (json& j) { j["envelopes"][0]["samples"][0]["pose"][3] = 4.0; }},
    {"\"envelopes[0].samples[0].index\" must have 3 integers",
     [] (json& j) {
       j["envelopes"][0]["samples"][0]["index"] = {1.5, 2, 3};
     }},
    {"\"envelopes\" is missing", [] (json& j) { j.erase ("envelopes"); }},
    {"\"gripper\": gripper JSON: finger length", [] (json& j) { j["gripper"]["finger"]["length"] = -0.1; }},
  };
  for (const Case& c : cases)
  {
    json j = json::parse (good);
    c.edit (j);
    GraspEnvelopeSet out;
    out.map_resolution = 42.f;
    EXPECT_FALSE (out.fromJson (j.dump ())) << "accepted an edit expecting: " << c.expected;
    const std::string& why = out.getLastError ();
    EXPECT_NE (why.find (c.expected), std::string::npos) << "expected \"" << c.expected << "\" in: " << why;
    EXPECT_EQ (out.map_resolution, 42.f); // untouched
  }
  // Not JSON at all, truncated, or not an object.
  for (const std::string& text :
       {std::string ("hello"), good.substr (0, good.size () / 2), std::string ("[1, 2]")})
  {
    GraspEnvelopeSet out;
    EXPECT_FALSE (out.fromJson (text));
    EXPECT_FALSE (out.getLastError ().empty ());
  }
}

TEST (GraspEnvelopeSet, SaveAndLoadFiles)
{
  const GraspEnvelopeSet set = exampleSet (PrimitiveShape::SPHERE);
  const std::string path = std::string (PCL_GE_BINARY_DIR) + "/test_grasp_envelope_set.json";
  ASSERT_TRUE (set.save (path));
  GraspEnvelopeSet back;
  ASSERT_TRUE (back.load (path)) << back.getLastError ();
  expectSameSet (set, back);
  std::remove (path.c_str ());
  EXPECT_FALSE (back.load (path));
  EXPECT_NE (back.getLastError ().find ("cannot read"), std::string::npos) << back.getLastError ();
  expectSameSet (set, back); // a failed load leaves the set as it was
  EXPECT_FALSE (set.save ("/nonexistent-directory/x.json"));
  std::string error;
  EXPECT_FALSE (set.save ("/nonexistent-directory/x.json", 2, true, &error));
  EXPECT_NE (error.find ("cannot write"), std::string::npos) << error;
}
