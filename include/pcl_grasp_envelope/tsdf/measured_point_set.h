#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <unordered_set>
#include <vector>

namespace pcl
{

/** \brief Measured points of one object as the sensor gave them, thinned to one point per cell
 * of a fine grid (the first point that falls into each cell).
 *
 * A TSDF keeps the average of its frames, which inconsistent poses or sparse depth can erase;
 * these points are the measurements themselves. The grasp envelope estimation certifies target
 * contact against them (OccupancySource::getTargetSurfacePoints()): each is a point the
 * sensor saw on the object, so a finger that sweeps one meets observed surface. */
class MeasuredPointSet
{
public:
  /** \brief Empty set thinning to cells of \a spacing metres (> 0 and finite; anything else
   * keeps every point no closer than 1 mm). */
  explicit MeasuredPointSet (float spacing = 0.0025f);

  /** \brief Cell size of the thinning grid, metres. */
  float getSpacing () const { return spacing_; }

  /** \brief Adds the finite points of \a points (map frame, metres) whose thinning cell holds
   * none yet; returns how many were added. */
  std::size_t add (const std::vector<Eigen::Vector3f>& points);

  /** \brief Appends to \a out the points inside \a region. */
  void getPointsInside (const Eigen::AlignedBox3f& region, std::vector<Eigen::Vector3f>& out) const;

  /** \brief Every point, in the order added. */
  const std::vector<Eigen::Vector3f>& getPoints () const { return points_; }

  /** \brief Number of points. */
  std::size_t size () const { return points_.size (); }

  /** \brief True without points. */
  bool empty () const { return points_.empty (); }

  /** \brief Removes every point (the spacing stays). */
  void clear ();

  /** \brief Writes the set to \a path (little-endian binary: "PCLGPTS1", version, spacing,
   * count, the points as float triples, CRC-32 of all bytes before it), through a temporary
   * renamed into place. On failure \a error (if given) names the cause, logged. */
  bool save (const std::string& path, std::string* error = nullptr) const;

  /** \brief Reads a set save() wrote, replacing this one only on success. Refuses a file
   * whose size does not match its count, a bad checksum, a spacing that is not positive and
   * finite, and points that are not finite. */
  bool load (const std::string& path, std::string* error = nullptr);

private:
  float spacing_;
  std::unordered_set<std::uint64_t> cells_;
  std::vector<Eigen::Vector3f> points_;
};

} // namespace pcl
