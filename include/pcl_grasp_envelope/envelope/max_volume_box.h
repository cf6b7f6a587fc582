#pragma once

#include <pcl_grasp_envelope/envelope/index_box.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace pcl
{

/** \brief Exact maximum-volume axis-aligned box of valid cells in a 3-D grid with per-axis
 * wrap-around (paper Sec. III-D); a 2-D or 1-D grid is a grid with axes of size 1.
 *
 * Boxes may cross the last-to-first border of a wrap axis; a box covering a whole wrap axis
 * is a ring (stored with lo = 0). Among boxes of equal volume the one ranked first by
 * IndexBox::rankedBefore wins (smaller lo, then smaller extent, lexicographic over axes 0, 1,
 * 2), so results are deterministic and equal to grasp_envelope::reference::maxVolumeBoxExhaustive.
 *
 * Algorithm (exact; replaces the paper's distance-transform search): the longest axis C is
 * stored as bitsets. For every range of the two other axes A and B (incrementally, by
 * extending a range by one cell and AND-ing its bitset), the cells along C valid over the
 * whole A × B range are a 1-D (circular, when C wraps) bit row; its longest run, found word by
 * word, gives the best box with those A and B ranges. Ranges whose best possible volume is
 * below the best found are pruned. Cost ≤ O(n_A² · n_B² · n_C / 64) word operations; for the
 * 15 × 100 × 7 grid a few thousand row scans.
 *
 * Top-N (computeTop) is greedy, as the paper: each next box is the maximum-volume box of the
 * valid cells not covered by the boxes before it, so the boxes are disjoint and ranked by
 * non-increasing volume.
 *
 * The valid mask is indexed like GraspEnvelopePrimitive: (i·n1 + j)·n2 + k (axis 0 slowest).
 */
class MaxVolumeBox
{
public:
  using Ptr = std::shared_ptr<MaxVolumeBox>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const MaxVolumeBox>; ///< shared pointer to const
  using Dimensions = std::array<int, 3>;                ///< cells per axis
  using WrapFlags = std::array<bool, 3>;                ///< wrap-around per axis

  /** \brief No grid yet: call setGrid(). */
  MaxVolumeBox () = default;

  /** \brief Grid of \a dims cells with wrap-around per axis (see setGrid). */
  MaxVolumeBox (const Dimensions& dims, const WrapFlags& wrap) { setGrid (dims, wrap); }

  /** \brief Sets the grid size and wrap flags. Throws pcl::BadArgumentException when a size is
   * below 1 or the grid has more than 2³¹ cells. Clears the input mask. */
  void setGrid (const Dimensions& dims, const WrapFlags& wrap);

  /** \brief Cells per axis of the grid. */
  const Dimensions& getDimensions () const { return dims_; }

  /** \brief Wrap flags of the grid. */
  const WrapFlags& getWrap () const { return wrap_; }

  /** \brief Valid cells: mask[(i·n1 + j)·n2 + k] != 0. Throws pcl::BadArgumentException when
   * the mask size is not n0 · n1 · n2 or no grid was set. */
  void setInputMask (const std::vector<std::uint8_t>& mask);

  /** \brief The maximum-volume box of valid cells; false (box untouched) when no cell is
   * valid. Throws pcl::BadArgumentException when no mask was set. */
  bool compute (IndexBox& box) const;

  /** \brief Up to \a n disjoint boxes, greedily (each the maximum of the cells left by the
   * previous ones); fewer when the valid cells run out. Returns the number found. */
  std::size_t computeTop (std::size_t n, std::vector<IndexBox>& boxes) const;

private:
  bool search (const std::vector<std::uint64_t>& rows, IndexBox& box) const;

  void clearBox (std::vector<std::uint64_t>& rows, const IndexBox& box) const;

  Dimensions dims_{{0, 0, 0}};
  WrapFlags wrap_{{false, false, false}};
  // Permutation: axis_[0] = A, axis_[1] = B (the short axes), axis_[2] = C (bit axis).
  std::array<int, 3> axis_{{0, 1, 2}};
  int words_ = 0;                   // 64-bit words per row along C
  std::vector<std::uint64_t> rows_; // rows_[(a · n_B + b) · words_ + w]
  bool has_mask_ = false;
};

namespace grasp_envelope
{
namespace reference
{

/** \brief Exhaustive maximum-volume box: every (lo, extent) is enumerated and checked cell by
 * cell; same tie-breaking as MaxVolumeBox. For tests and --verify; slow on large grids
 * (about n0² n1² n2² cell checks). \a mask as in MaxVolumeBox::setInputMask. False when no
 * cell is valid. */
bool maxVolumeBoxExhaustive (const std::array<int, 3>& dims, const std::array<bool, 3>& wrap,
                             const std::vector<std::uint8_t>& mask, IndexBox& box);

/** \brief Greedy top-N with maxVolumeBoxExhaustive (the reference of MaxVolumeBox::computeTop). */
std::vector<IndexBox> topMaxVolumeBoxesExhaustive (const std::array<int, 3>& dims,
                                                   const std::array<bool, 3>& wrap,
                                                   std::vector<std::uint8_t> mask, std::size_t n);

} // namespace reference
} // namespace grasp_envelope

} // namespace pcl
