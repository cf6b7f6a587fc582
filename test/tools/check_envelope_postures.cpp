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
sampleMesh (const std::string& path, float spacing, std::vector<Eigen::Vector3f>& out)
{
  pcl::PolygonMesh mesh;
  if (pcl::io::loadPLYFile (path, mesh) < 0)
    throw std::runtime_error ("cannot read " + path);
  pcl::PointCloud<pcl::PointXYZ> v;
  pcl::fromPCLPointCloud2 (mesh.cloud, v);
  for (const auto& poly : mesh.polygons)
    for (std::size_t k = 1; k + 1 < poly.vertices.size (); ++k)
    {
      const Eigen::Vector3f a = v[poly.vertices[0]].getVector3fMap (),
                            b = v[poly.vertices[k]].getVector3fMap (),
                            c = v[poly.vertices[k + 1]].getVector3fMap ();
      const int n
        = std::max (1, static_cast<int> (std::ceil (std::max ((b - a).norm (), (c - a).norm ()) / spacing)));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j)
          out.push_back (a + (b - a) * (static_cast<float> (i) / n) + (c - a) * (static_cast<float> (j) / n));
    }
}

} // namespace

int
main (int argc, char** argv)
{
  if (argc < 2)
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
  const nlohmann::json doc = nlohmann::json::parse (in);
  const auto g = pcl_ge_test::OracleGripper::fromJsonText (doc.at ("gripper").dump ());

  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint8_t> is_target;
  if (!pcd.empty ())
  {
    pcl::PointCloud<pcl::PointXYZL> cloud;
    if (pcl::io::loadPCDFile (pcd, cloud) < 0)
      return 1;
    for (const auto& p : cloud)
      if (std::isfinite (p.x) && std::isfinite (p.y) && std::isfinite (p.z))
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
        sampleMesh (e.path ().string (), spacing,
                    n == "object-" + std::to_string (target_id) + ".ply" ? target : objects);
    }
    sampleMesh ((fs::path (gt_dir) / "scene_mesh.ply").string (), spacing, scene);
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
      const auto verdict = pcl_ge_test::checkPosture (
        g, pose, s.at ("q_min").get<float> (), s.at ("q_max").get<float> (), points, is_target, tolerance);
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
