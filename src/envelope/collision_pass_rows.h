#pragma once
// Private helpers of the collision pass (collision_pass.cpp, approach_pass.cpp): the per-posture
// rows the collision table's runs write into, and the sample poses the exact tests need.
//
// Per slice posture the state lives in rows of 2·n1 entries: a run that starts at sample
// j0 < n1 and spans ≤ n1 samples never wraps inside the row, and the two halves are folded
// (j and j + n1 are the same sample) at the end.

#include <pcl_grasp_envelope/envelope/collision_map.h>
#include <pcl_grasp_envelope/envelope/grasp_envelope_primitive.h>
#include <pcl_grasp_envelope/envelope/point_cloud_occupancy_source.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** Per-posture rows of 2·n1 entries that the collision table's rules write into: palm bits
 * (1 occupied, 2 unknown), the q_min and q_max levels (occupied and unknown apart) and the
 * grown-contact flag. */
struct SampleRows
{
  std::vector<std::uint8_t> palm, qlo, qhi, qhi_unknown, contact;

  explicit SampleRows (std::size_t total) :
    palm (total, 0), qlo (total, 0), qhi (total, CollisionMap::kOpeningLevels),
    qhi_unknown (total, CollisionMap::kOpeningLevels), contact (total, 0)
  {
  }
};

/** One bit per entry of the per-posture rows: a run of a cell is skipped when none of the
 * entries it covers is marked. */
class RowMask
{
public:
  RowMask (std::size_t postures, std::size_t row) : words_ ((row + 63) / 64), bits_ (postures * words_, 0) {}

  /** Marks entry \a x of posture \a p. */
  void set (std::size_t p, std::size_t x) { bits_[p * words_ + (x >> 6)] |= std::uint64_t (1) << (x & 63); }

  /** True when an entry in [x, x + n) of posture \a p is marked (n ≥ 1, x + n ≤ row). */
  bool any (std::size_t p, std::size_t x, std::size_t n) const;

private:
  std::size_t words_;
  std::vector<std::uint64_t> bits_;
};

/** Ring index of the first sample of a run of a cell at ring step \a t (in [0, n1)). */
template <typename Run>
inline int
runStart (const Run& r, int t, int n1)
{
  const int j0 = t - r.s_end;
  return j0 < 0 ? j0 + n1 : j0;
}

/** Calls \a f (c, j) for every sample of run \a r of a cell at ring step \a t: j is the
 * sample's ring index, c = posture · n1 + j its index in per-(posture, ring) arrays. */
template <typename Run, typename F>
inline void
forRunSamples (const Run& r, int t, int n1, F&& f)
{
  int j = runStart (r, t, n1);
  const std::size_t base = static_cast<std::size_t> (r.posture) * n1;
  for (int i = 0; i < r.length; ++i, ++j)
  {
    if (j >= n1)
      j -= n1;
    f (base + j, j);
  }
}

/** Applies the collision table to one cell whose palm and finger runs (at ring step \a t) are
 * given, for the postures marked in \a live (and, with \a alive, only runs covering a marked
 * entry): palm hits, q_min (target) and q_max (obstacles; unknown cells when the fingers treat
 * them as occupied), and grown contact. Returns the runs visited. */
std::size_t
applyCellRules (std::uint8_t flags, bool palm_unknown_occupied, bool fingers_unknown_occupied,
                std::pair<const CollisionMap::PalmRun*, const CollisionMap::PalmRun*> palm_runs,
                std::pair<const CollisionMap::FingerRun*, const CollisionMap::FingerRun*> finger_runs, int t,
                int n1, std::size_t row, const std::vector<std::uint8_t>& live, const std::uint8_t* open_lo,
                const std::uint8_t* open_hi, SampleRows& rows, const RowMask* alive = nullptr);

/** Primitive-to-gripper transforms of samples, computed on first use. */
class SamplePoseCache
{
public:
  SamplePoseCache (const GraspEnvelopePrimitive& grid, std::size_t size) :
    grid_ (grid), dims2_ (grid.getDimensions ()[2]), poses_ (size), have_ (size, 0)
  {
  }

  /** The transform of sample (posture, ring index j), stored at \a c = posture · n1 + j. */
  const Eigen::Isometry3f& toGripper (std::size_t c, int posture, int j)
  {
    if (!have_[c])
    {
      poses_[c]
        = grid_.samplePose (GraspEnvelopePrimitive::Index{posture / dims2_, j, posture % dims2_}).inverse ();
      have_[c] = 1;
    }
    return poses_[c];
  }

private:
  const GraspEnvelopePrimitive& grid_;
  int dims2_;
  std::vector<Eigen::Isometry3f> poses_;
  std::vector<std::uint8_t> have_;
};

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
