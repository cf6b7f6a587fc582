// MaxVolumeBox (Sec. III-D): the fast search equals the exhaustive reference, wrap-around,
// deterministic ties, greedy top-N.
#include <pcl_grasp_envelope/envelope/max_volume_box.h>

#include <pcl/exceptions.h>

#include <gtest/gtest.h>

#include <random>
#include <sstream>

using pcl::IndexBox;
using pcl::MaxVolumeBox;
using Dims = std::array<int, 3>;
using Wrap = std::array<bool, 3>;
using Mask = std::vector<std::uint8_t>;

namespace
{

std::size_t
at (const Dims& d, int i, int j, int k)
{
  return (static_cast<std::size_t> (i) * d[1] + j) * d[2] + k;
}

IndexBox
box (Dims lo, Dims extent)
{
  IndexBox b;
  b.lo = lo;
  b.extent = extent;
  return b;
}

// Every cell of b is valid in mask.
bool
allValid (const Dims& d, const Mask& mask, const IndexBox& b)
{
  for (int i = 0; i < b.extent[0]; ++i)
    for (int j = 0; j < b.extent[1]; ++j)
      for (int k = 0; k < b.extent[2]; ++k)
        if (!mask[at (d, (b.lo[0] + i) % d[0], (b.lo[1] + j) % d[1], (b.lo[2] + k) % d[2])])
          return false;
  return true;
}

std::string
describe (const Dims& d, const Wrap& w, const Mask& mask)
{
  std::ostringstream s;
  s << "grid " << d[0] << "x" << d[1] << "x" << d[2] << " wrap " << w[0] << w[1] << w[2] << "\n";
  for (int i = 0; i < d[0]; ++i)
  {
    for (int j = 0; j < d[1]; ++j)
    {
      for (int k = 0; k < d[2]; ++k)
        s << (mask[at (d, i, j, k)] ? '1' : '.');
      s << ' ';
    }
    s << "\n";
  }
  return s.str ();
}

IndexBox
fastBest (const Dims& d, const Wrap& w, const Mask& mask, bool* found = nullptr)
{
  MaxVolumeBox search (d, w);
  search.setInputMask (mask);
  IndexBox b;
  const bool ok = search.compute (b);
  if (found)
    *found = ok;
  return b;
}

} // namespace

TEST (MaxVolumeBox, EmptyGridHasNoBox)
{
  const Dims d{4, 5, 3};
  MaxVolumeBox search (d, {false, true, false});
  search.setInputMask (Mask (60, 0));
  IndexBox b = box ({1, 1, 1}, {1, 1, 1});
  EXPECT_FALSE (search.compute (b));
  EXPECT_EQ (b, box ({1, 1, 1}, {1, 1, 1})); // untouched
  std::vector<IndexBox> top;
  EXPECT_EQ (search.computeTop (5, top), 0u);
  EXPECT_TRUE (top.empty ());
}

TEST (MaxVolumeBox, FullGridIsTheWholeGrid)
{
  for (const Wrap& w : {Wrap{false, false, false}, Wrap{true, true, true}, Wrap{false, true, false}})
  {
    const Dims d{15, 100, 7};
    const IndexBox b = fastBest (d, w, Mask (10500, 1));
    EXPECT_EQ (b, box ({0, 0, 0}, {15, 100, 7}));
    EXPECT_EQ (b.volume (), 10500u);
  }
}

TEST (MaxVolumeBox, CrossesWrapBorder)
{
  const Dims d{3, 20, 2};
  Mask mask (d[0] * d[1] * d[2], 0);
  // Angles 17..19 and 0..3 valid for all i, k: a run of 7 across the border.
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k)
      for (int j : {17, 18, 19, 0, 1, 2, 3})
        mask[at (d, i, j, k)] = 1;
  // And a run of 5 that does not cross.
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k)
      for (int j = 8; j < 13; ++j)
        mask[at (d, i, j, k)] = 1;
  const IndexBox wrapped = fastBest (d, {false, true, false}, mask);
  EXPECT_EQ (wrapped, box ({0, 17, 0}, {3, 7, 2}));
  EXPECT_TRUE (wrapped.crossesBorder (1, d));
  EXPECT_EQ (wrapped.hi (d)[1], 3); // hi < lo: the box crosses the border
  EXPECT_TRUE (wrapped.contains ({1, 0, 1}, d));
  EXPECT_TRUE (wrapped.contains ({1, 19, 1}, d));
  EXPECT_FALSE (wrapped.contains ({1, 10, 1}, d));
  // Without wrap the longest run is 8..12.
  EXPECT_EQ (fastBest (d, {false, false, false}, mask), box ({0, 8, 0}, {3, 5, 2}));
}

TEST (MaxVolumeBox, CrossesWrapBorderOnAShortAxisAndOnMultiWordRows)
{
  // Wrap on a short axis (not the bit axis) and a bit axis longer than 64 cells.
  const Dims d{6, 130, 1};
  Mask mask (d[0] * d[1], 0);
  for (int i : {4, 5, 0})
    for (int j = 120; j < 130 + 9; ++j)
      mask[at (d, i, j % 130, 0)] = 1;
  const IndexBox b = fastBest (d, {true, true, false}, mask);
  EXPECT_EQ (b, box ({4, 120, 0}, {3, 19, 1}));
  IndexBox r;
  ASSERT_TRUE (pcl::grasp_envelope::reference::maxVolumeBoxExhaustive (d, {true, true, false}, mask, r));
  EXPECT_EQ (b, r);
}

TEST (MaxVolumeBox, FullRingIsStoredWithLoZero)
{
  const Dims d{4, 12, 3};
  Mask mask (d[0] * d[1] * d[2], 0);
  for (int j = 0; j < 12; ++j)
    for (int i = 1; i < 3; ++i)
      mask[at (d, i, j, 1)] = 1;
  const IndexBox b = fastBest (d, {false, true, false}, mask);
  EXPECT_EQ (b, box ({1, 0, 1}, {2, 12, 1}));
  EXPECT_FALSE (b.crossesBorder (1, d));
  EXPECT_TRUE (b.isValid (d, {false, true, false}));
  // The same cells on a plain axis: the run is the whole axis as well.
  EXPECT_EQ (fastBest (d, {false, false, false}, mask), box ({1, 0, 1}, {2, 12, 1}));
}

TEST (MaxVolumeBox, TiesGoToTheSmallestLoThenTheSmallestExtent)
{
  const Dims d{5, 10, 5};
  Mask mask (250, 0);
  // Two 2x2x2 cubes of equal volume: the one with the smaller lo wins.
  for (const Dims& lo : {Dims{3, 6, 3}, Dims{0, 2, 1}})
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k)
          mask[at (d, lo[0] + i, lo[1] + j, lo[2] + k)] = 1;
  EXPECT_EQ (fastBest (d, {false, false, false}, mask), box ({0, 2, 1}, {2, 2, 2}));
  // An L of three cells from one corner: extents (1, 2, 1) and (2, 1, 1) tie at lo (0, 0, 0);
  // the smaller extent, lexicographically, is (1, 2, 1).
  Mask l (250, 0);
  l[at (d, 0, 0, 0)] = l[at (d, 1, 0, 0)] = l[at (d, 0, 1, 0)] = 1;
  EXPECT_EQ (fastBest (d, {false, false, false}, l), box ({0, 0, 0}, {1, 2, 1}));
  // Equal runs around a ring: the smaller start.
  const Dims r{1, 10, 1};
  Mask ring (10, 0);
  for (int j : {1, 2, 6, 7})
    ring[j] = 1;
  EXPECT_EQ (fastBest (r, {false, true, false}, ring), box ({0, 1, 0}, {1, 2, 1}));
}

TEST (MaxVolumeBox, TwoDimensionalGridIsAGridWithAnAxisOfSizeOne)
{
  const Dims d{1, 8, 6};
  Mask mask (48, 1);
  mask[at (d, 0, 3, 2)] = 0;
  mask[at (d, 0, 5, 4)] = 0;
  IndexBox r;
  ASSERT_TRUE (pcl::grasp_envelope::reference::maxVolumeBoxExhaustive (d, {false, true, false}, mask, r));
  const IndexBox b = fastBest (d, {false, true, false}, mask);
  EXPECT_EQ (b, r);
  EXPECT_EQ (b.extent[0], 1);
  EXPECT_TRUE (allValid (d, mask, b));
}

TEST (MaxVolumeBox, TopBoxesAreDisjointAndNonIncreasing)
{
  const Dims d{15, 100, 7};
  std::mt19937 rng (11);
  Mask mask (10500);
  for (auto& m : mask)
    m = (rng () % 100) < 85;
  MaxVolumeBox search (d, {false, true, false});
  search.setInputMask (mask);
  std::vector<IndexBox> top;
  ASSERT_EQ (search.computeTop (6, top), 6u);
  std::vector<int> owner (10500, -1);
  for (std::size_t n = 0; n < top.size (); ++n)
  {
    EXPECT_TRUE (allValid (d, mask, top[n]));
    if (n > 0)
      EXPECT_LE (top[n].volume (), top[n - 1].volume ());
    for (int i = 0; i < d[0]; ++i)
      for (int j = 0; j < d[1]; ++j)
        for (int k = 0; k < d[2]; ++k)
          if (top[n].contains ({i, j, k}, d))
          {
            EXPECT_EQ (owner[at (d, i, j, k)], -1)
              << "boxes " << owner[at (d, i, j, k)] << " and " << n << " overlap";
            owner[at (d, i, j, k)] = static_cast<int> (n);
          }
  }
  IndexBox first;
  ASSERT_TRUE (search.compute (first));
  EXPECT_EQ (first, top[0]);
}

TEST (MaxVolumeBox, EqualsExhaustiveSearchOnRandomGrids)
{
  // Varied sizes (including rows longer than 64 cells and axes of size 1), densities and wrap
  // flags; some grids get planted boxes so that large boxes occur too.
  const double densities[] = {0.2, 0.5, 0.7, 0.85, 0.95, 1.0};
  int grids = 0;
  for (unsigned seed = 1; seed <= 1200; ++seed)
  {
    std::mt19937 rng (seed);
    Dims d;
    for (int a = 0; a < 3; ++a)
      d[a] = 1 + static_cast<int> (rng () % 7);
    if (seed % 10 == 0)
      d[rng () % 3] = 60 + static_cast<int> (rng () % 20); // a long axis, multi-word on 65+
    const Wrap w{(rng () & 1) != 0, (rng () & 1) != 0, (rng () & 1) != 0};
    const double density = densities[rng () % 6];
    std::uniform_real_distribution<double> u (0.0, 1.0);
    Mask mask (static_cast<std::size_t> (d[0]) * d[1] * d[2]);
    for (auto& m : mask)
      m = u (rng) < density;
    if (seed % 3 == 0)
    {
      Dims lo, ext;
      for (int a = 0; a < 3; ++a)
      {
        lo[a] = static_cast<int> (rng () % d[a]);
        ext[a] = 1 + static_cast<int> (rng () % d[a]);
        if (!w[a])
          ext[a] = std::min (ext[a], d[a] - lo[a]);
      }
      for (int i = 0; i < ext[0]; ++i)
        for (int j = 0; j < ext[1]; ++j)
          for (int k = 0; k < ext[2]; ++k)
            mask[at (d, (lo[0] + i) % d[0], (lo[1] + j) % d[1], (lo[2] + k) % d[2])] = 1;
    }
    IndexBox expected, actual;
    bool found_fast = false;
    const bool found_ref = pcl::grasp_envelope::reference::maxVolumeBoxExhaustive (d, w, mask, expected);
    actual = fastBest (d, w, mask, &found_fast);
    ASSERT_EQ (found_fast, found_ref) << "seed " << seed << "\n" << describe (d, w, mask);
    if (found_ref)
    {
      ASSERT_EQ (actual, expected) << "seed " << seed << ": fast " << actual.toString () << " volume "
                                   << actual.volume () << ", exhaustive " << expected.toString ()
                                   << " volume " << expected.volume () << "\n"
                                   << describe (d, w, mask);
      ASSERT_TRUE (allValid (d, mask, actual)) << "seed " << seed;
      ASSERT_TRUE (actual.isValid (d, w)) << "seed " << seed;
    }
    if (seed % 4 == 0)
    {
      MaxVolumeBox search (d, w);
      search.setInputMask (mask);
      std::vector<IndexBox> top;
      search.computeTop (4, top);
      const auto ref_top = pcl::grasp_envelope::reference::topMaxVolumeBoxesExhaustive (d, w, mask, 4);
      ASSERT_EQ (top, ref_top) << "seed " << seed << " (top 4)\n" << describe (d, w, mask);
    }
    ++grids;
  }
  EXPECT_EQ (grids, 1200);
}

TEST (MaxVolumeBox, RejectsBadInput)
{
  EXPECT_THROW (MaxVolumeBox ({0, 5, 5}, {false, false, false}), pcl::BadArgumentException);
  EXPECT_THROW (MaxVolumeBox ({5, -1, 5}, {false, false, false}), pcl::BadArgumentException);
  EXPECT_THROW (MaxVolumeBox ({1 << 11, 1 << 11, 1 << 11}, {false, false, false}), pcl::BadArgumentException);
  MaxVolumeBox search ({3, 4, 5}, {false, true, false});
  IndexBox b;
  EXPECT_THROW (search.compute (b), pcl::BadArgumentException); // no mask yet
  try
  {
    search.setInputMask (Mask (59, 1));
    FAIL () << "no exception";
  }
  catch (const pcl::BadArgumentException& e)
  {
    EXPECT_NE (std::string (e.what ()).find ("59 entries"), std::string::npos) << e.what ();
  }
  MaxVolumeBox unset;
  EXPECT_THROW (unset.setInputMask (Mask (1, 1)), pcl::BadArgumentException);
  EXPECT_THROW (
    pcl::grasp_envelope::reference::maxVolumeBoxExhaustive ({3, 4, 5}, {false, false, false}, Mask (3, 1), b),
    pcl::BadArgumentException);
}

TEST (IndexBox, ValidityNamesTheProblem)
{
  const Dims d{5, 10, 3};
  const Wrap w{false, true, false};
  std::string why;
  EXPECT_TRUE (box ({0, 8, 0}, {5, 4, 3}).isValid (d, w));
  EXPECT_FALSE (box ({1, 0, 0}, {5, 1, 1}).isValid (d, w, &why));
  EXPECT_NE (why.find ("past the end"), std::string::npos) << why;
  EXPECT_FALSE (box ({0, 3, 0}, {1, 10, 1}).isValid (d, w, &why));
  EXPECT_NE (why.find ("ring"), std::string::npos) << why;
  EXPECT_FALSE (box ({0, 0, 0}, {0, 1, 1}).isValid (d, w, &why));
  EXPECT_FALSE (box ({0, 10, 0}, {1, 1, 1}).isValid (d, w, &why));
}
