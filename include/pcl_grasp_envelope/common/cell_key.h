#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace pcl
{
namespace grasp_envelope
{

/** \brief Cell (or block) coordinates a CellKey can hold: |i| < kCellKeyRange per axis
 * (±10⁶ cells: ±10 km at 1 cm). */
constexpr int kCellKeyRange = 1 << 20;

/** \brief Packs integer grid coordinates into one 64-bit hash-map key: 21 bits per axis,
 * x in the high bits, z in the low bits. Coordinates must satisfy |i| < kCellKeyRange
 * (cellKeyInRange()); others wrap. */
inline std::uint64_t
packCellKey (int x, int y, int z)
{
  constexpr std::uint64_t mask = (std::uint64_t (1) << 21) - 1;
  return ((std::uint64_t (x + kCellKeyRange) & mask) << 42)
         | ((std::uint64_t (y + kCellKeyRange) & mask) << 21) | (std::uint64_t (z + kCellKeyRange) & mask);
}

/** \copydoc packCellKey(int, int, int) */
inline std::uint64_t
packCellKey (const Eigen::Vector3i& c)
{
  return packCellKey (c.x (), c.y (), c.z ());
}

/** \brief Inverse of packCellKey(). */
inline Eigen::Vector3i
unpackCellKey (std::uint64_t key)
{
  constexpr std::uint64_t mask = (std::uint64_t (1) << 21) - 1;
  return {static_cast<int> ((key >> 42) & mask) - kCellKeyRange,
          static_cast<int> ((key >> 21) & mask) - kCellKeyRange,
          static_cast<int> (key & mask) - kCellKeyRange};
}

/** \brief True when packCellKey() represents \a c exactly. */
inline bool
cellKeyInRange (const Eigen::Vector3i& c)
{
  return (c.array ().abs () < kCellKeyRange).all ();
}

/** \brief Hash of packed keys for open-addressing maps (tsl::robin_map masks the hash with a
 * power of two, and packed keys are very regular): the splitmix64 finalizer. */
struct CellKeyHash
{
  /** \brief The hash of key \a k. */
  std::size_t operator() (std::uint64_t k) const noexcept
  {
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ull;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebull;
    k ^= k >> 31;
    return static_cast<std::size_t> (k);
  }
};

} // namespace grasp_envelope
} // namespace pcl
