#pragma once

#include <array>
#include <cstddef>
#include <string>

namespace pcl
{

/** \brief An axis-aligned box of cells in a 3-D sample grid whose axes may wrap around.
 *
 * Along axis a the box covers the `extent[a]` cells lo[a], lo[a] + 1, … taken modulo the
 * axis size n_a: on a wrap axis a box may cross the last-to-first border, and then
 * hi(dims)[a] < lo[a]. An extent equal to n_a on a wrap axis is the whole ring; it is always
 * stored with lo = 0 (the canonical form, so equal boxes compare equal). Plain axes need
 * lo + extent ≤ n. Indices are (i, j, k) along grid axes 0, 1, 2.
 */
struct IndexBox
{
  std::array<int, 3> lo{{0, 0, 0}};     ///< first cell along each axis
  std::array<int, 3> extent{{0, 0, 0}}; ///< number of cells along each axis (≥ 1 for a box)

  /** \brief Number of cells, extent[0] · extent[1] · extent[2]. */
  std::size_t volume () const
  {
    return static_cast<std::size_t> (extent[0]) * static_cast<std::size_t> (extent[1])
           * static_cast<std::size_t> (extent[2]);
  }

  /** \brief Last cell along each axis, (lo + extent − 1) mod n: below lo when the box crosses
   * the border of a wrap axis. */
  std::array<int, 3> hi (const std::array<int, 3>& dims) const
  {
    std::array<int, 3> h;
    for (int a = 0; a < 3; ++a)
      h[a] = dims[a] > 0 ? (lo[a] + extent[a] - 1) % dims[a] : 0;
    return h;
  }

  /** \brief True when cell \a index (0 ≤ index[a] < dims[a]) lies in the box. */
  bool contains (const std::array<int, 3>& index, const std::array<int, 3>& dims) const
  {
    for (int a = 0; a < 3; ++a)
    {
      int offset = (index[a] - lo[a]) % dims[a];
      if (offset < 0)
        offset += dims[a];
      if (offset >= extent[a])
        return false;
    }
    return true;
  }

  /** \brief True when the box crosses the last-to-first border of axis \a a (and is not the
   * whole ring). */
  bool crossesBorder (int a, const std::array<int, 3>& dims) const
  {
    return extent[a] < dims[a] && lo[a] + extent[a] > dims[a];
  }

  /** \brief True when the box is well formed for a grid of \a dims with \a wrap flags: extents
   * in [1, n], lo in [0, n), plain axes not crossing the end, whole rings with lo = 0. A
   * check: nothing is logged.
   * \param[in] dims samples per axis
   * \param[in] wrap wrap flag per axis
   * \param[out] error receives what is wrong when not null */
  bool isValid (const std::array<int, 3>& dims, const std::array<bool, 3>& wrap,
                std::string* error = nullptr) const;

  /** \brief The deterministic order of MaxVolumeBox: larger volume first, then smaller lo
   * (lexicographic over axes 0, 1, 2), then smaller extent (lexicographic). */
  bool rankedBefore (const IndexBox& o) const
  {
    if (volume () != o.volume ())
      return volume () > o.volume ();
    if (lo != o.lo)
      return lo < o.lo;
    return extent < o.extent;
  }

  /** \brief Same lo and extent (boxes are canonical, so equal cells compare equal). */
  bool operator== (const IndexBox& o) const { return lo == o.lo && extent == o.extent; }
  /** \brief Not operator==. */
  bool operator!= (const IndexBox& o) const { return !(*this == o); }

  /** \brief "lo (i, j, k) extent (a, b, c)" for messages. */
  std::string toString () const;
};

} // namespace pcl
