#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/pipeline/collision_map_cache.h>

#include <pcl/console/print.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>

namespace fs = std::filesystem;

std::string
pcl::CollisionMapCache::Entry::describe () const
{
  switch (origin)
  {
  case Origin::CACHE_FILE:
    return "cache " + path;
  case Origin::PRECOMPUTED_AND_CACHED:
    return "precomputed, cached in " + path;
  case Origin::PRECOMPUTED:
  default:
    return "precomputed";
  }
}

std::string
pcl::CollisionMapCache::getPath (const GripperModel& gripper, const GraspEnvelopePrimitive& primitive,
                                 float resolution) const
{
  if (directory_.empty ())
    return "";
  // The name tells gripper geometry, grid and resolution apart; load() checks them again.
  char name[160];
  const std::uint64_t grid_hash = std::hash<std::string> () (primitive.getParameterSignature ());
  std::snprintf (name, sizeof (name), "collision_map_%s_%gmm_%016llx_%08llx.gecm",
                 primitive.getTypeName ().c_str (), static_cast<double> (resolution) * 1000.0,
                 static_cast<unsigned long long> (gripper.parameterHash ()),
                 static_cast<unsigned long long> (grid_hash & 0xffffffffULL));
  return (fs::path (directory_) / name).string ();
}

bool
pcl::CollisionMapCache::obtain (const GripperModel& gripper, const GraspEnvelopePrimitive& primitive,
                                float resolution, Entry& entry)
{
  last_error_.clear ();
  entry = Entry ();
  const std::string path = getPath (gripper, primitive, resolution);
  std::error_code ec;
  if (!path.empty () && fs::exists (path, ec))
  {
    auto map = std::make_shared<CollisionMap> ();
    if (map->load (path, gripper, primitive, resolution))
    {
      entry.map = map;
      entry.origin = Origin::CACHE_FILE;
      entry.path = path;
      return true;
    }
    entry.rejected = map->getLastError ().empty () ? path + " cannot be read" : map->getLastError ();
    // The reasons load() gives name the file.
    PCL_WARN ("[pcl::CollisionMapCache::obtain] not using the cached collision map: %s; precomputing it\n",
              entry.rejected.c_str ());
  }

  CollisionMapPrecompute precompute;
  precompute.setGripper (gripper);
  GraspEnvelopePrimitive grid = primitive;
  grid.setPose (Eigen::Isometry3f::Identity ());
  precompute.setPrimitive (grid);
  precompute.setResolution (resolution);
  auto map = std::make_shared<CollisionMap> ();
  if (!precompute.compute (*map))
    return grasp_envelope::reportError ("pcl::CollisionMapCache::obtain",
                                        "cannot precompute the collision map for gripper "
                                          + gripper.getName () + " at " + std::to_string (resolution)
                                          + " m: " + precompute.getLastError (),
                                        &last_error_);
  entry.map = map;
  entry.origin = Origin::PRECOMPUTED;
  if (path.empty ())
    return true;

  // Write beside and rename, so that concurrent runs never read a half-written file; the
  // rename also replaces a rejected file.
  fs::create_directories (directory_, ec);
  const std::string tmp
    = path + ".tmp"
      + std::to_string (std::hash<std::string> () (
        path + std::to_string (std::chrono::steady_clock::now ().time_since_epoch ().count ())));
  bool cached = false;
  if (!ec && map->save (tmp))
  {
    fs::rename (tmp, path, ec);
    cached = !ec;
  }
  if (!cached)
  {
    std::error_code ignored;
    fs::remove (tmp, ignored);
    const std::string detail = ec ? ": " + ec.message () : "";
    PCL_WARN ("[pcl::CollisionMapCache::obtain] could not cache the collision map in %s%s\n",
              directory_.c_str (), detail.c_str ());
    return true;
  }
  entry.origin = Origin::PRECOMPUTED_AND_CACHED;
  entry.path = path;
  return true;
}
