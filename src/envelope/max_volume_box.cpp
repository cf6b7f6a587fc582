#include <pcl_grasp_envelope/envelope/max_volume_box.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <sstream>

namespace
{

// Longest extent a box starting at lo may have along an axis of n cells. A whole ring is
// only generated from lo = 0, its canonical form.
inline int
maxExtent (int lo, int n, bool wrap)
{
  if (wrap)
    return lo == 0 ? n : n - 1;
  return n - lo;
}

// Index of the first set bit at or after pos in a row of n bits (n when none). Bits at or
// beyond n are zero in every row.
inline int
nextSet (const std::uint64_t* row, int words, int n, int pos)
{
  if (pos >= n)
    return n;
  int w = pos >> 6;
  std::uint64_t x = row[w] & (~std::uint64_t (0) << (pos & 63));
  while (x == 0)
  {
    if (++w >= words)
      return n;
    x = row[w];
  }
  return std::min (n, (w << 6) + __builtin_ctzll (x));
}

// Index of the first clear bit at or after pos (n when none before n).
inline int
nextClear (const std::uint64_t* row, int words, int n, int pos)
{
  if (pos >= n)
    return n;
  int w = pos >> 6;
  std::uint64_t x = ~row[w] & (~std::uint64_t (0) << (pos & 63));
  while (x == 0)
  {
    if (++w >= words)
      return n;
    x = ~row[w];
  }
  return std::min (n, (w << 6) + __builtin_ctzll (x));
}

// Longest run of set bits in a row of n bits, circular when wrap. Ties go to the smallest
// start; a run crossing the end starts at its first bit before the end; a full row is the
// ring (0, n). Returns length 0 for an empty row.
inline void
longestRun (const std::uint64_t* row, int words, int n, bool wrap, int& best_start, int& best_length)
{
  best_start = 0;
  best_length = 0;
  int first_end = -1; // end of the run starting at bit 0, if any
  int pos = 0;
  int last_start = -1, last_end = -1;
  while (true)
  {
    const int s = nextSet (row, words, n, pos);
    if (s >= n)
      break;
    const int e = nextClear (row, words, n, s + 1);
    if (s == 0)
      first_end = e;
    last_start = s;
    last_end = e;
    if (e - s > best_length)
    {
      best_length = e - s;
      best_start = s;
    }
    pos = e + 1;
  }
  if (!wrap || best_length == 0)
    return;
  if (first_end == n)
  {
    best_start = 0; // the whole ring
    best_length = n;
    return;
  }
  if (first_end > 0 && last_end == n && last_start > 0)
  {
    // The last and first runs join across the border. The first run alone is no longer a
    // candidate (the joined run contains it); if it was the best, the joined run is longer.
    const int joined = (n - last_start) + first_end;
    if (joined > best_length || best_start == 0)
    {
      best_length = joined;
      best_start = last_start;
    }
  }
}

// longestRun for rows of at most 128 bits, without a loop over the runs: doubling windows.
// r_k has bit i set when bits i … i + 2^k − 1 are all set; the longest run length L is then
// assembled greedily from the highest k down, keeping the window starts s that still fit, and
// the lowest start left is the first longest run. A circular row with a clear bit is rotated
// to start at its first clear bit (a run crossing the end becomes one linear run) and the
// starts are mapped back; same results (ties, crossing runs, whole ring) as longestRun.
inline void
longestRun128 (unsigned __int128 x, int n, bool wrap, int& best_start, int& best_length)
{
  using U = unsigned __int128;
  best_start = 0;
  best_length = 0;
  if (x == 0)
    return;
  const U all = n == 128 ? ~U (0) : ((U (1) << n) - 1);
  int z = 0; // rotation: the row starts at its first clear bit
  if (wrap)
  {
    if (x == all)
    {
      best_length = n; // the whole ring
      return;
    }
    const U clear = ~x & all;
    const std::uint64_t lo = static_cast<std::uint64_t> (clear);
    z = lo ? __builtin_ctzll (lo) : 64 + __builtin_ctzll (static_cast<std::uint64_t> (clear >> 64));
    if (z > 0)
      x = ((x >> z) | (x << (n - z))) & all;
  }
  U r[8];
  r[0] = x;
  int K = 0;
  while (K < 7 && (2 << K) <= n)
  {
    const U next = r[K] & (r[K] >> (1 << K));
    if (next == 0)
      break;
    r[++K] = next;
  }
  U s = x;
  int L = 1;
  for (int k = K; k >= 0; --k)
  {
    if (L + (1 << k) > n)
      continue;
    const U cand = s & (r[k] >> L);
    if (cand != 0)
    {
      s = cand;
      L += 1 << k;
    }
  }
  auto lowest = [] (U v)
  {
    const std::uint64_t lo = static_cast<std::uint64_t> (v);
    return lo ? __builtin_ctzll (lo) : 64 + __builtin_ctzll (static_cast<std::uint64_t> (v >> 64));
  };
  best_length = L;
  if (z == 0)
  {
    best_start = lowest (s);
    return;
  }
  // rotated start q is original (q + z) mod n: the starts q ≥ n − z come first
  const U high = s >> (n - z);
  best_start = high != 0 ? lowest (high) : lowest (s) + z;
}

} // namespace

void
pcl::MaxVolumeBox::setGrid (const Dimensions& dims, const WrapFlags& wrap)
{
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a)
  {
    if (dims[a] < 1)
    {
      std::ostringstream s;
      s << "MaxVolumeBox: grid size along axis " << a << " is " << dims[a] << " (needs at least 1)";
      throw pcl::BadArgumentException (s.str (), __FILE__, "setGrid", __LINE__);
    }
    cells *= static_cast<std::size_t> (dims[a]);
    if (cells > (std::size_t (1) << 31))
      throw pcl::BadArgumentException ("MaxVolumeBox: the grid has more than 2^31 cells", __FILE__, "setGrid",
                                       __LINE__);
  }
  dims_ = dims;
  wrap_ = wrap;
  // The bit axis C is the longest (ties: the lowest index); A and B keep their order.
  int c = 0;
  for (int a = 1; a < 3; ++a)
    if (dims[a] > dims[c])
      c = a;
  int k = 0;
  for (int a = 0; a < 3; ++a)
    if (a != c)
      axis_[k++] = a;
  axis_[2] = c;
  words_ = (dims[c] + 63) / 64;
  rows_.clear ();
  has_mask_ = false;
}

void
pcl::MaxVolumeBox::setInputMask (const std::vector<std::uint8_t>& mask)
{
  const std::size_t cells = static_cast<std::size_t> (dims_[0]) * dims_[1] * dims_[2];
  if (cells == 0)
    throw pcl::BadArgumentException ("MaxVolumeBox: setGrid() must be called before setInputMask()", __FILE__,
                                     "setInputMask", __LINE__);
  if (mask.size () != cells)
  {
    std::ostringstream s;
    s << "MaxVolumeBox: the mask has " << mask.size () << " entries, the grid " << dims_[0] << " x "
      << dims_[1] << " x " << dims_[2] << " has " << cells << " cells";
    throw pcl::BadArgumentException (s.str (), __FILE__, "setInputMask", __LINE__);
  }
  const int nB = dims_[axis_[1]];
  rows_.assign (static_cast<std::size_t> (dims_[axis_[0]]) * nB * words_, 0);
  // Per grid axis: the row index step and the bit step of one cell along it.
  std::array<std::size_t, 3> row_step{{0, 0, 0}};
  std::array<int, 3> bit_step{{0, 0, 0}};
  row_step[axis_[0]] = static_cast<std::size_t> (nB) * words_;
  row_step[axis_[1]] = words_;
  bit_step[axis_[2]] = 1;
  const std::uint8_t* in = mask.data ();
  for (int i = 0; i < dims_[0]; ++i)
    for (int j = 0; j < dims_[1]; ++j)
    {
      std::size_t row = i * row_step[0] + j * row_step[1];
      int bit = i * bit_step[0] + j * bit_step[1];
      for (int k = 0; k < dims_[2]; ++k, ++in, row += row_step[2], bit += bit_step[2])
        if (*in)
          rows_[row + (bit >> 6)] |= std::uint64_t (1) << (bit & 63);
    }
  has_mask_ = true;
}

bool
pcl::MaxVolumeBox::search (const std::vector<std::uint64_t>& rows, IndexBox& result) const
{
  const int A = axis_[0], B = axis_[1], C = axis_[2];
  const int nA = dims_[A], nB = dims_[B], nC = dims_[C];
  const int W = words_;
  std::vector<std::uint64_t> mask_a (static_cast<std::size_t> (nB) * W);
  std::vector<std::uint64_t> m (W);
  bool found = false;
  IndexBox best;
  std::size_t best_volume = 0;

  // run_cap[sb · (nB + 1) + lb]: an upper bound on the longest run along C of the A × B range
  // (sa, la) × (sb, lb). Extending the A range only removes cells, so the run found for la
  // bounds every longer la (Sec. III-D's pruning by an upper bound on the volume).
  std::vector<int> run_cap (static_cast<std::size_t> (nB) * (nB + 1));
  for (int sa = 0; sa < nA; ++sa)
  {
    const int max_la = maxExtent (sa, nA, wrap_[A]);
    std::fill (run_cap.begin (), run_cap.end (), nC);
    std::copy (rows.begin () + static_cast<std::ptrdiff_t> (sa) * nB * W,
               rows.begin () + static_cast<std::ptrdiff_t> (sa + 1) * nB * W, mask_a.begin ());
    for (int la = 1; la <= max_la; ++la)
    {
      if (la > 1)
      {
        const std::uint64_t* add = rows.data () + static_cast<std::size_t> ((sa + la - 1) % nA) * nB * W;
        for (std::size_t w = 0; w < mask_a.size (); ++w)
          mask_a[w] &= add[w];
      }
      // Rows of the A range empty everywhere: longer A ranges are empty too.
      bool any = false;
      for (std::uint64_t w : mask_a)
        if (w)
        {
          any = true;
          break;
        }
      if (!any)
        break;
      // Even the whole B axis and C axis could not beat the best: longer A ranges may still.
      if (found && static_cast<std::size_t> (max_la) * nB * nC < best_volume)
        break;
      if (found && static_cast<std::size_t> (la) * nB * nC < best_volume)
        continue;
      for (int sb = 0; sb < nB; ++sb)
      {
        const int max_lb = maxExtent (sb, nB, wrap_[B]);
        std::copy (mask_a.begin () + static_cast<std::ptrdiff_t> (sb) * W,
                   mask_a.begin () + static_cast<std::ptrdiff_t> (sb + 1) * W, m.begin ());
        for (int lb = 1; lb <= max_lb; ++lb)
        {
          if (lb > 1)
          {
            const std::uint64_t* add = mask_a.data () + static_cast<std::size_t> ((sb + lb - 1) % nB) * W;
            bool nonzero = false;
            for (int w = 0; w < W; ++w)
              nonzero |= (m[w] &= add[w]) != 0;
            if (!nonzero)
              break;
          }
          int& cap = run_cap[static_cast<std::size_t> (sb) * (nB + 1) + lb];
          if (found && static_cast<std::size_t> (la) * max_lb * cap < best_volume)
            break; // longer B ranges have runs ≤ cap as well
          if (found && static_cast<std::size_t> (la) * lb * cap < best_volume)
            continue;
          int start, length;
          if (W == 1)
            longestRun128 (m[0], nC, wrap_[C], start, length);
          else if (W == 2)
            longestRun128 (m[0] | (static_cast<unsigned __int128> (m[1]) << 64), nC, wrap_[C], start, length);
          else
            longestRun (m.data (), W, nC, wrap_[C], start, length);
          cap = length;
          if (length == 0)
            break;
          const std::size_t volume = static_cast<std::size_t> (la) * lb * length;
          if (!found || volume >= best_volume)
          {
            IndexBox candidate;
            candidate.lo[A] = sa;
            candidate.extent[A] = la;
            candidate.lo[B] = sb;
            candidate.extent[B] = lb;
            candidate.lo[C] = start;
            candidate.extent[C] = length;
            if (!found || candidate.rankedBefore (best))
            {
              best = candidate;
              best_volume = volume;
              found = true;
            }
          }
          // Longer B ranges keep at most this run along C.
          if (static_cast<std::size_t> (la) * max_lb * length < best_volume)
            break;
        }
      }
    }
  }
  if (found)
    result = best;
  return found;
}

void
pcl::MaxVolumeBox::clearBox (std::vector<std::uint64_t>& rows, const IndexBox& box) const
{
  const int A = axis_[0], B = axis_[1], C = axis_[2];
  const int nB = dims_[B];
  // The box's cells along C as a bit row, cleared from every row of its A × B range.
  std::vector<std::uint64_t> keep (words_, ~std::uint64_t (0));
  for (int dc = 0; dc < box.extent[C]; ++dc)
  {
    const int c = (box.lo[C] + dc) % dims_[C];
    keep[c >> 6] &= ~(std::uint64_t (1) << (c & 63));
  }
  for (int da = 0; da < box.extent[A]; ++da)
  {
    const int a = (box.lo[A] + da) % dims_[A];
    for (int db = 0; db < box.extent[B]; ++db)
    {
      const int b = (box.lo[B] + db) % dims_[B];
      std::uint64_t* row = rows.data () + (static_cast<std::size_t> (a) * nB + b) * words_;
      for (int w = 0; w < words_; ++w)
        row[w] &= keep[w];
    }
  }
}

bool
pcl::MaxVolumeBox::compute (IndexBox& box) const
{
  if (!has_mask_)
    throw pcl::BadArgumentException ("MaxVolumeBox: setInputMask() must be called before compute()", __FILE__,
                                     "compute", __LINE__);
  return search (rows_, box);
}

std::size_t
pcl::MaxVolumeBox::computeTop (std::size_t n, std::vector<IndexBox>& boxes) const
{
  if (!has_mask_)
    throw pcl::BadArgumentException ("MaxVolumeBox: setInputMask() must be called before computeTop()",
                                     __FILE__, "computeTop", __LINE__);
  boxes.clear ();
  std::vector<std::uint64_t> rows = rows_;
  IndexBox box;
  while (boxes.size () < n && search (rows, box))
  {
    boxes.push_back (box);
    clearBox (rows, box);
  }
  return boxes.size ();
}

// ------------------------------------------------------------------------------ reference

bool
pcl::grasp_envelope::reference::maxVolumeBoxExhaustive (const std::array<int, 3>& dims,
                                                        const std::array<bool, 3>& wrap,
                                                        const std::vector<std::uint8_t>& mask,
                                                        IndexBox& result)
{
  for (int a = 0; a < 3; ++a)
    if (dims[a] < 1)
      throw pcl::BadArgumentException (
        "grasp_envelope::reference::maxVolumeBoxExhaustive: a grid size is below 1", __FILE__,
        "maxVolumeBoxExhaustive", __LINE__);
  const int n0 = dims[0], n1 = dims[1], n2 = dims[2];
  if (mask.size () != static_cast<std::size_t> (n0) * n1 * n2)
    throw pcl::BadArgumentException (
      "grasp_envelope::reference::maxVolumeBoxExhaustive: the mask size does not match the grid", __FILE__,
      "maxVolumeBoxExhaustive", __LINE__);
  auto valid = [&] (int i, int j, int k)
  { return mask[(static_cast<std::size_t> (i % n0) * n1 + (j % n1)) * n2 + (k % n2)] != 0; };
  bool found = false;
  IndexBox best;
  for (int l0 = 0; l0 < n0; ++l0)
    for (int l1 = 0; l1 < n1; ++l1)
      for (int l2 = 0; l2 < n2; ++l2)
        for (int e0 = 1; e0 <= maxExtent (l0, n0, wrap[0]); ++e0)
          for (int e1 = 1; e1 <= maxExtent (l1, n1, wrap[1]); ++e1)
            for (int e2 = 1; e2 <= maxExtent (l2, n2, wrap[2]); ++e2)
            {
              // The box with extent e2 − 1 was checked: check the new slab of cells at e2 − 1.
              bool all = true;
              for (int i = 0; i < e0 && all; ++i)
                for (int j = 0; j < e1 && all; ++j)
                  all = valid (l0 + i, l1 + j, l2 + e2 - 1);
              if (!all)
                break; // every longer extent along axis 2 contains this invalid slab
              IndexBox candidate;
              candidate.lo = {l0, l1, l2};
              candidate.extent = {e0, e1, e2};
              if (!found || candidate.rankedBefore (best))
              {
                best = candidate;
                found = true;
              }
            }
  if (found)
    result = best;
  return found;
}

std::vector<pcl::IndexBox>
pcl::grasp_envelope::reference::topMaxVolumeBoxesExhaustive (const std::array<int, 3>& dims,
                                                             const std::array<bool, 3>& wrap,
                                                             std::vector<std::uint8_t> mask, std::size_t n)
{
  std::vector<IndexBox> boxes;
  IndexBox box;
  while (boxes.size () < n && maxVolumeBoxExhaustive (dims, wrap, mask, box))
  {
    boxes.push_back (box);
    for (int i = 0; i < box.extent[0]; ++i)
      for (int j = 0; j < box.extent[1]; ++j)
        for (int k = 0; k < box.extent[2]; ++k)
          mask[(static_cast<std::size_t> ((box.lo[0] + i) % dims[0]) * dims[1] + (box.lo[1] + j) % dims[1])
                 * dims[2]
               + (box.lo[2] + k) % dims[2]]
            = 0;
  }
  return boxes;
}
