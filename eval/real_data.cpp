#include "real_data.h"

#include <pcl_grasp_envelope/envelope/grasp_envelope_estimation.h>
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>
#include <pcl_grasp_envelope/segmentation/target_primitive_fitting.h>
#include <pcl_grasp_envelope/segmentation/unlabelled_instance_segmentation.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include "evaluation_geometry.h"
#include "support/instance_matching.h"

namespace fs = std::filesystem;

namespace pcl_ge_eval
{

namespace
{

double
msSince (std::chrono::steady_clock::time_point t)
{
  return std::chrono::duration<double, std::milli> (std::chrono::steady_clock::now () - t).count ();
}

} // namespace

bool
evaluateMosd (const std::string& data_dir, float resolution, const std::string& cache_dir,
              const std::string& csv_path)
{
  const fs::path dir = fs::path (data_dir) / "mosd_tabletop";
  std::vector<std::string> scenes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator (dir, ec))
    if (e.path ().extension () == ".pcd")
      scenes.push_back (e.path ().stem ().string ());
  if (ec || scenes.empty ())
  {
    std::cerr << "pcl_ge_evaluate: no mOSD scenes in " << dir << "\n";
    return false;
  }
  std::sort (scenes.begin (), scenes.end ());
  std::ofstream csv (csv_path);
  if (!csv)
  {
    std::cerr << "pcl_ge_evaluate: cannot write " << csv_path << "\n";
    return false;
  }
  csv << "scene,object,points,shape,radius,rms,status,t_fit,t_map,t_envelopes,q,envelopes,valid,postures,"
         "palm_hits,finger_hits,contact,scene_objects,scene_matched,scene_segments,t_segment\n";
  const pcl::GripperModel gripper = pcl::GripperModel::velvetFingers ();
  const auto g = oracleGripper (gripper);
  for (const auto& name : scenes)
  {
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZRGBL>> ();
    if (pcl::io::loadPCDFile ((dir / (name + ".pcd")).string (), *cloud) != 0)
    {
      std::cerr << "pcl_ge_evaluate: cannot read " << name << ".pcd\n";
      return false;
    }
    // segmentation figures of the scene
    auto t = std::chrono::steady_clock::now ();
    pcl::UnlabelledInstanceSegmentation<pcl::PointXYZRGBL> segmentation;
    segmentation.setInputCloud (cloud);
    segmentation.setClusterSizeLimits (300, 1000000);
    pcl::InstanceSegmentation found;
    std::vector<std::vector<int>> segments;
    if (segmentation.segment (found))
      for (const auto& c : found.clusters)
        segments.push_back (c.indices);
    const double t_segment = msSince (t);
    const auto truth = pcl_ge_test::mosdObjects (*cloud, 500);
    const std::size_t matched = pcl_ge_test::matchByIoU (truth, segments, 0.5);

    // the table's normal towards the camera: the up vector
    std::set<std::uint32_t> objects;
    Eigen::Vector3f up = Eigen::Vector3f::Zero ();
    if (pcl_ge_test::mosdTableUp (*cloud, up, objects) < 100)
      continue;
    // every observed point, for the oracle
    TruthCloud observed;
    for (const auto& p : *cloud)
      if (std::isfinite (p.x))
      {
        observed.points.push_back (p.getVector3fMap ());
        observed.normals.push_back (Eigen::Vector3f::Zero ());
        observed.ids.push_back (p.label / 10);
      }
    const TruthIndex index (observed, 0.02f);
    for (const std::uint32_t id : objects)
    {
      auto target = std::make_shared<pcl::PointCloud<pcl::PointXYZ>> ();
      for (const auto& p : *cloud)
        if (std::isfinite (p.x) && p.label / 10 == id)
          target->push_back (pcl::PointXYZ (p.x, p.y, p.z));
      csv << name << ',' << id << ',' << target->size () << ',';
      const auto tail = [&] () {
        csv << ',' << truth.size () << ',' << matched << ',' << segments.size () << ',' << t_segment << '\n';
      };
      if (target->size () < 50)
      {
        csv << ",,,\"too few points\",,,,,,,,,,,";
        tail ();
        continue;
      }
      t = std::chrono::steady_clock::now ();
      pcl::TargetPrimitiveFitting<pcl::PointXYZ> fit;
      fit.setInputCloud (target);
      fit.setUpVector (up);
      pcl::TargetPrimitive prim;
      const bool fitted = fit.compute (prim);
      const double t_fit = msSince (t);
      if (!fitted)
      {
        csv << ",,,\"no primitive fits\"," << t_fit << ",,,,,,,,,,";
        tail ();
        continue;
      }
      csv << pcl::primitiveShapeName (prim.shape) << ',' << prim.radius << ',' << prim.rms_residual << ',';
      pcl::GraspEnvelopePrimitive grid (prim.shape);
      grid.setPose (prim.pose);
      t = std::chrono::steady_clock::now ();
      pcl::CollisionMapCache cache (cache_dir);
      pcl::CollisionMapCache::Entry entry;
      if (!cache.obtain (gripper, grid, resolution, entry))
      {
        csv << "\"collision map failed\"," << t_fit << ",,,,,,,,,";
        tail ();
        continue;
      }
      const double t_map = msSince (t);
      pcl::GraspEnvelopeEstimation<pcl::PointXYZRGBL> est;
      est.setInputCloud (cloud);
      est.setTargetLabel (id, 10);
      est.setPrimitive (grid);
      est.setCollisionMap (entry.map);
      est.setGripper (gripper);
      est.setMaxEnvelopes (5);
      est.setTargetShape (prim.shape, prim.pose, prim.radius, prim.height);
      std::vector<pcl::GraspEnvelope> envelopes;
      t = std::chrono::steady_clock::now ();
      const bool ok = est.compute (envelopes);
      const double t_env = msSince (t);
      std::size_t postures = 0, palm = 0, fingers = 0, contact = 0;
      for (const auto& env : envelopes)
        for (std::size_t n = 0; n < env.memberCount (); ++n)
        {
          // contact within 1 mm of an observed target point (the points are the only truth)
          const auto v = checkTruthPosture (g, index, id, env.memberPose (n), env.q_min, env.q_max, 0.001f);
          ++postures;
          palm += v.palm_points > 0;
          fingers += v.finger_points > 0;
          contact += v.contact;
        }
      csv << (ok ? "ok" : "\"estimation failed\"") << ',' << t_fit << ',' << t_map << ',' << t_env << ','
          << (envelopes.empty () ? 0 : envelopes.front ().quality) << ',' << envelopes.size () << ','
          << est.getValidCount () << ',' << postures << ',' << palm << ',' << fingers << ',' << contact;
      tail ();
      csv.flush ();
    }
  }
  return true;
}

} // namespace pcl_ge_eval
