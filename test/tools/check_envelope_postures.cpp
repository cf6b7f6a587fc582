// check_envelope_postures: every posture an envelope JSON lists, checked by the test oracle
// (test/support/gripper_oracle.h) against the real scene points or the simulator's true meshes.
//
//   check_envelope_postures envelope.json --pcd scene.pcd --target-label L [--label-divisor D]
//   check_envelope_postures envelope.json --ground-truth DIR --target-id N  (pcl_ge_simulate output)
//   options: --tolerance T (contact tolerance, m; default 0.005), --spacing S (mesh sampling, m)
//
// Prints, per envelope and in total: postures listed, postures whose palm holds a scene point,
// whose fingers at the mid opening hold one, and whose closing fingers meet no target point
// first (no contact). Exit 0 whatever it finds (it measures; the tests assert).
#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "support/gripper_oracle.h"

namespace fs = std::filesystem;

namespace
{

void
sampleMesh (const std::string& path, float spacing, const Eigen::AlignedBox3f& region,
            std::vector<Eigen::Vector3f>& out)
{
  pcl::PolygonMesh mesh;
  if (pcl::io::loadPLYFile (path, mesh) < 0)
    throw std::runtime_error ("cannot read " + path);
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  for (const auto& poly : mesh.polygons)
    for (std::size_t k = 1; k + 1 < poly.vertices.size (); ++k)
    {
      Eigen::Vector3f p0 = v[poly.vertices[0]].getVector3fMap (), p1 = v[poly.vertices[k]].getVector3fMap (),
                      apex = v[poly.vertices[k + 1]].getVector3fMap ();
      Eigen::AlignedBox3f box;
      box.extend (p0).extend (p1).extend (apex);
      if (!box.intersects (region))
        continue;
      // rows parallel to the longest edge, about one spacing apart in both directions
      if ((apex - p1).norm () > (p1 - p0).norm ())
        std::swap (p0, apex);
      if ((p0 - apex).norm () > (p1 - p0).norm ())
        std::swap (p1, apex);
      const Eigen::Vector3f base = p1 - p0;
      const float height = base.norm () > 0.f ? base.cross (apex - p0).norm () / base.norm () : 0.f;
      const int rows = std::max (1, static_cast<int> (std::ceil (height / spacing)));
      for (int r = 0; r <= rows; ++r)
      {
        const float t = static_cast<float> (r) / rows;
        const Eigen::Vector3f from = p0 + t * (apex - p0), to = p1 + t * (apex - p1);
        const int n = std::max (1, static_cast<int> (std::ceil ((to - from).norm () / spacing)));
        for (int i = 0; i <= n; ++i)
        {
          const Eigen::Vector3f p = from + (to - from) * (static_cast<float> (i) / n);
          if (region.contains (p))
            out.push_back (p);
        }
      }
    }
}

} // namespace

int
main (int argc, char** argv)
{
  if (argc < 2 || std::string (argv[1]) == "--help" || std::string (argv[1]) == "-h")
  {
    std::cerr
      << "usage: check_envelope_postures envelope.json (--pcd F --target-label L [--label-divisor D] | "
         "--ground-truth DIR --target-id N) [--tolerance T] [--spacing S]\n";
    return 2;
  }
  std::string json_path = argv[1], pcd, gt_dir;
  std::uint32_t target_label = 0, divisor = 1, target_id = 0;
  float tolerance = 0.005f, spacing = 0.002f;
  for (int i = 2; i + 1 < argc; i += 2)
  {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--pcd")
      pcd = v;
    else if (a == "--ground-truth")
      gt_dir = v;
    else if (a == "--target-label")
      target_label = std::stoul (v);
    else if (a == "--label-divisor")
      divisor = std::stoul (v);
    else if (a == "--target-id")
      target_id = std::stoul (v);
    else if (a == "--tolerance")
      tolerance = std::stof (v);
    else if (a == "--spacing")
      spacing = std::stof (v);
    else
    {
      std::cerr << "unknown option " << a << "\n";
      return 2;
    }
  }
  std::ifstream in (json_path);
  if (!in)
  {
    std::cerr << "cannot read " << json_path << "\n";
    return 2;
  }
  const nlohmann::json doc = nlohmann::json::parse (in, nullptr, false);
  if (doc.is_discarded () || !doc.is_object ())
  {
    std::cerr << json_path << " is not a JSON document\n";
    return 2;
  }
  const auto g = pcl_ge_test::OracleGripper::fromJsonText (doc.at ("gripper").dump ());

  // Only points a posture can reach matter: keep those near the postures' positions.
  Eigen::AlignedBox3f region;
  {
    Eigen::AlignedBox3f reach;
    for (const auto& env : doc.at ("envelopes"))
      for (const auto& s : env.at ("samples"))
        reach.extend (Eigen::Vector3f (s.at ("pose")[0].get<float> (), s.at ("pose")[1].get<float> (),
                                       s.at ("pose")[2].get<float> ()));
    const float r = g.palm_size.norm () + g.palm_center.norm () + g.finger_base + g.finger_length
                    + g.finger_width + g.finger_thickness + tolerance;
    reach.min ().array () -= r;
    reach.max ().array () += r;
    region = reach;
  }
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
  if (!pcd.empty ())
  {
    pcl::PointCloud<pcl::PointXYZL> cloud;
    if (pcl::io::loadPCDFile (pcd, cloud) < 0)
      return 1;
    for (const auto& p : cloud)
      if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z)
          && region.contains (p.getVector3fMap ()))
      {
        points.push_back (p.getVector3fMap ());
        is_target.push_back (p.label / divisor == target_label ? 1 : 0);
      }
  }
  else
  {
    std::vector<Eigen::Vector3f> target, objects, scene;
    for (const auto& e : fs::directory_iterator (gt_dir))
    {
      const std::string n = e.path ().filename ().string ();
      if (n.rfind ("object-", 0) == 0 && e.path ().extension () == ".ply")
        sampleMesh (e.path ().string (), spacing, region,
                    n == "object-" + std::to_string (target_id) + ".ply" ? target : objects);
    }
    sampleMesh ((fs::path (gt_dir) / "scene_mesh.ply").string (), spacing, region, scene);
    // scene_mesh.ply holds objects and background: keep as background what no object mesh covers
    pcl::PointCloud<pcl::PointXYZ>::Ptr objs (new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto* set : {&target, &objects})
      for (const auto& p : *set)
        objs->push_back ({p.x (), p.y (), p.z ()});
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud (objs);
    std::vector<int> idx (1);
    std::vector<float> d2 (1);
    for (const auto& p : target)
      points.push_back (p), is_target.push_back (1);
    for (const auto& p : objects)
      points.push_back (p), is_target.push_back (0);
    for (const auto& p : scene)
      if (tree.nearestKSearch (pcl::PointXYZ (p.x (), p.y (), p.z ()), 1, idx, d2) < 1
          || d2[0] > spacing * spacing)
        points.push_back (p), is_target.push_back (0);
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr all (new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : points)
    all->push_back ({p.x (), p.y (), p.z ()});
  pcl::KdTreeFLANN<pcl::PointXYZ> tree_all;
  tree_all.setInputCloud (all);
  const float reach_radius = g.palm_size.norm () + g.palm_center.norm () + g.finger_base + g.finger_length
                             + g.finger_width + g.finger_thickness + tolerance;
  std::vector<int> found;
  std::vector<float> found_d2;
  std::size_t total = 0, palm = 0, finger = 0, no_contact = 0, obstacle_first = 0;
  for (const auto& env : doc.at ("envelopes"))
  {
    std::size_t n = 0, np = 0, nf = 0, nc = 0, no = 0;
    for (const auto& s : env.at ("samples"))
    {
      const auto& v = s.at ("pose");
      Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
      pose.translation () = Eigen::Vector3f (v[0].get<float> (), v[1].get<float> (), v[2].get<float> ());
      pose.linear ()
        = Eigen::Quaternionf (v[6].get<float> (), v[3].get<float> (), v[4].get<float> (), v[5].get<float> ())
            .normalized ()
            .toRotationMatrix ();
      // the points within the gripper's reach of this posture
      std::vector<Eigen::Vector3f> near;
      std::vector<std::uint8_t> near_target;
      tree_all.radiusSearch (pcl::PointXYZ (v[0].get<float> (), v[1].get<float> (), v[2].get<float> ()),
                             reach_radius, found, found_d2);
      for (const int k : found)
        near.push_back (points[k]), near_target.push_back (is_target[k]);
      const auto verdict = pcl_ge_test::checkPosture (
        g, pose, s.at ("q_min").get<float> (), s.at ("q_max").get<float> (), near, near_target, tolerance);
      ++n;
      np += verdict.palm_points > 0;
      nf += verdict.finger_points > 0;
      nc += !verdict.contact;
      no += verdict.met_obstacle_first;
    }
    std::cout << "envelope " << env.at ("rank") << ": " << n << " postures, palm hits " << np
              << ", finger hits " << nf << ", no contact " << nc << " (obstacle met first " << no << ")\n";
    total += n, palm += np, finger += nf, no_contact += nc, obstacle_first += no;
  }
  std::cout << "total: " << total << " postures, palm hits " << palm << ", finger hits " << finger
            << ", no contact " << no_contact << " (obstacle met first " << obstacle_first << "), "
            << points.size () << " scene points, " << std::count (is_target.begin (), is_target.end (), 1)
            << " target\n";
  return 0;
}
