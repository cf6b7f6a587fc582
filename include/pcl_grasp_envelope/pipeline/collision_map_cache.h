#pragma once

#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <cstdint>
#include <memory>
#include <string>

namespace pcl
{

/** \brief Collision maps kept in a directory, so that a gripper, primitive grid and resolution
 * are precomputed once (about a second for the paper's grid at 1 cm) and loaded afterwards.
 *
 * A map is filed under a name made of the primitive type, the resolution in millimetres, the
 * gripper's parameter hash and a hash of the grid's parameters; the file itself records all
 * three, and a file is used only when CollisionMap::load() accepts it for exactly the gripper,
 * grid and resolution asked for. Any other file under that name (another gripper, grid or
 * resolution, an older format, a truncated or corrupted file) is never used: it is reported
 * with PCL_WARN, the map is precomputed and the file replaced. New files are written beside
 * the target and renamed onto it, so concurrent runs never read a half-written map. A
 * directory that cannot be written is not an error: the map is then precomputed and kept
 * nowhere (with a PCL_WARN).
 *
 * \code
 * pcl::CollisionMapCache cache ("cache");
 * pcl::CollisionMapCache::Entry entry;
 * if (cache.obtain (gripper, primitive, 0.01f, entry))
 *   estimation.setCollisionMap (entry.map); // entry.describe (): "cache cache/collision_map_…"
 * \endcode
 */
class CollisionMapCache
{
public:
  using Ptr = std::shared_ptr<CollisionMapCache>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const CollisionMapCache>; ///< shared pointer to const

  /** \brief Where obtain() got a map from. */
  enum class Origin : std::uint8_t
  {
    CACHE_FILE,             ///< loaded from a compatible file of the directory
    PRECOMPUTED_AND_CACHED, ///< precomputed, then written to the directory
    PRECOMPUTED             ///< precomputed and kept nowhere (no directory, or it cannot be written)
  };

  /** \brief A map obtain() returned, and where it came from. */
  struct Entry
  {
    CollisionMap::ConstPtr map;          ///< the map (null until obtain() succeeds)
    Origin origin = Origin::PRECOMPUTED; ///< where it came from
    std::string path;                    ///< the file it was loaded from or written to; empty when none
    /** \brief Why a file found under the map's name was not used (it was then replaced),
     * empty when none was found or it was used. */
    std::string rejected;

    /** \brief "cache <path>", "precomputed, cached in <path>" or "precomputed". */
    std::string describe () const;
  };

  /** \brief A cache without directory: every obtain() precomputes and keeps nothing. */
  CollisionMapCache () = default;

  /** \brief A cache in \a directory (created when a map is first written; empty: none). */
  explicit CollisionMapCache (const std::string& directory) : directory_ (directory) {}

  /** \brief The directory maps are kept in (empty: none). */
  void setDirectory (const std::string& directory) { directory_ = directory; }
  /** \brief The directory maps are kept in (empty: none). */
  const std::string& getDirectory () const { return directory_; }

  /** \brief The file a map for these would be kept in; empty without a directory.
   * \param[in] gripper the gripper geometry
   * \param[in] primitive the sample grid (its pose is irrelevant)
   * \param[in] resolution cell size of the map, metres */
  std::string getPath (const GripperModel& gripper, const GraspEnvelopePrimitive& primitive,
                       float resolution) const;

  /** \brief The collision map for \a gripper, \a primitive's grid and \a resolution: loaded
   * from the directory when a compatible file is there, else precomputed (and written there).
   * \param[in] gripper the gripper geometry
   * \param[in] primitive the sample grid (its pose is irrelevant: the map is built for the
   * grid at the identity)
   * \param[in] resolution cell size of the map and of the scene cells it is used with, metres
   * \param[out] entry the map and where it came from
   * \return false with getLastError() when the map cannot be precomputed (invalid gripper,
   * resolution ≤ 0, a grid too large for the map's tables). */
  bool obtain (const GripperModel& gripper, const GraspEnvelopePrimitive& primitive, float resolution,
               Entry& entry);

  /** \brief Why the last obtain() failed (empty after a success). */
  const std::string& getLastError () const { return last_error_; }

private:
  std::string directory_;
  std::string last_error_;
};

} // namespace pcl
