#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/pipeline/next_best_view.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <sstream>

namespace
{

constexpr float kPi = static_cast<float> (M_PI);

// Visibility states of a grid cell.
enum : std::uint8_t
{
  kFree = 0,
  kUnknown = 1, // never observed, inside the source's bounds
  kOccupied = 2
};

// Why a line of sight does not count.
enum class Sight
{
  SEEN,
  OUT_OF_RANGE,
  OUT_OF_VIEW,
  OCCLUDED_OCCUPIED,
  OCCLUDED_UNKNOWN
};

std::string
numberText (float x)
{
  std::ostringstream s;
  s << x;
  return s.str ();
}

std::string
vectorText (const Eigen::Vector3f& v)
{
  std::ostringstream s;
  s << "(" << v.x () << ", " << v.y () << ", " << v.z () << ")";
  return s.str ();
}

// The cells of the source whose centres lie in a box, as visibility states; every other cell
// (its centre outside the source's bounds) is free: nothing was ever seen there.
class VisibilityGrid
{
public:
  // Cells c0..c1 (inclusive) of size res.
  bool fetch (const pcl::OccupancySource& source, float res, const Eigen::Vector3i& c0,
              const Eigen::Vector3i& c1, const Eigen::AlignedBox3f& bounds, std::string& error)
  {
    c0_ = c0;
    dims_ = c1 - c0 + Eigen::Vector3i::Ones ();
    if ((dims_.array () <= 0).any ())
    {
      dims_.setZero ();
      return true;
    }
    const std::size_t slab = static_cast<std::size_t> (dims_.x ()) * dims_.y ();
    states_.assign (slab * dims_.z (), kFree);
    // z-slabs of at most ~4 M cells bound the cell list a query appends.
    const int depth = static_cast<int> (std::max<std::size_t> (1, (std::size_t (1) << 22) / slab));
    std::vector<pcl::OccupancyCell> cells;
    for (int z0 = c0.z (); z0 <= c1.z (); z0 += depth)
    {
      const int z1 = std::min (c1.z (), z0 + depth - 1);
      // Cells whose centres (c + ½)·res lie in [c0·res, (c1 + 1)·res].
      const Eigen::AlignedBox3f region (Eigen::Vector3f (c0.x (), c0.y (), z0) * res,
                                        Eigen::Vector3f (c1.x () + 1, c1.y () + 1, z1 + 1) * res);
      cells.clear ();
      if (!source.getCells (region, res, true, cells))
      {
        error = "the occupancy source could not list the cells of the region " + vectorText (region.min ())
                + " – " + vectorText (region.max ());
        return false;
      }
      for (const auto& cell : cells)
      {
        std::uint8_t* s = at (cell.index);
        if (!s || cell.label == pcl::CellLabel::FREE)
          continue;
        if (cell.label != pcl::CellLabel::UNKNOWN)
          *s = kOccupied;
        else if (*s != kOccupied
                 && bounds.contains ((cell.index.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * res))
          *s = kUnknown;
      }
    }
    return true;
  }

  // First and one-past-last cell of the grid (empty when nothing was fetched).
  const Eigen::Vector3i& first () const { return c0_; }
  Eigen::Vector3i end () const { return c0_ + dims_; }

  std::uint8_t state (const Eigen::Vector3i& c) const
  {
    const std::uint8_t* s = const_cast<VisibilityGrid*> (this)->at (c);
    return s ? *s : static_cast<std::uint8_t> (kFree);
  }

private:
  std::uint8_t* at (const Eigen::Vector3i& c)
  {
    const Eigen::Vector3i l = c - c0_;
    if ((l.array () < 0).any () || (l.array () >= dims_.array ()).any ())
      return nullptr;
    return &states_[static_cast<std::size_t> (l.x ())
                    + static_cast<std::size_t> (dims_.x ())
                        * (static_cast<std::size_t> (l.y ())
                           + static_cast<std::size_t> (dims_.y ()) * l.z ())];
  }

  Eigen::Vector3i c0_ = Eigen::Vector3i::Zero ();
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero ();
  std::vector<std::uint8_t> states_;
};

Eigen::Vector3i
cellOf (const Eigen::Vector3f& p, float res)
{
  return (p / res).array ().floor ().cast<int> ();
}

// Amanatides–Woo traversal of the line from the centre of cell dest to the camera at p0: the
// first cell on the way (dest excluded, the camera's included) that blocks the sight. Walking
// from the cell outwards meets the clutter about it first; the walk stops where the line
// leaves the grid, beyond which every cell is free.
Sight
traceSight (const VisibilityGrid& grid, const Eigen::Vector3f& p0, const Eigen::Vector3i& dest, float res,
            bool unknown_occludes)
{
  const Eigen::Vector3d a = dest.cast<double> () + Eigen::Vector3d::Constant (0.5);
  const Eigen::Vector3d b = p0.cast<double> () / res;
  const Eigen::Vector3d d = b - a;
  // The part [t0, t1] of the line x(t) = a + t·d, t in [0, 1], inside the grid's box.
  if ((grid.end ().array () <= grid.first ().array ()).any ())
    return Sight::SEEN; // nothing fetched: no cell of the source on the way
  const Eigen::Vector3d lo = grid.first ().cast<double> (), hi = grid.end ().cast<double> ();
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k)
  {
    if (d[k] == 0.0)
    {
      if (a[k] < lo[k] || a[k] > hi[k])
        return Sight::SEEN;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
    if (ta > tb)
      std::swap (ta, tb);
    t0 = std::max (t0, ta);
    t1 = std::min (t1, tb);
  }
  if (!(t0 <= t1))
    return Sight::SEEN;
  const Eigen::Vector3i camera = b.array ().floor ().cast<int> ();
  Eigen::Vector3i cell = dest;
  if (t0 > 0.0)
  {
    cell = (a + t0 * d).array ().floor ().cast<int> ();
    for (int k = 0; k < 3; ++k) // the entry point lies on the box: keep its cell inside
      cell[k] = std::clamp (cell[k], grid.first ()[k], grid.end ()[k] - 1);
  }
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;
  for (int k = 0; k < 3; ++k)
  {
    if (d[k] > 0.0)
    {
      step[k] = 1;
      t_delta[k] = 1.0 / d[k];
      t_max[k] = (cell[k] + 1 - a[k]) / d[k];
    }
    else if (d[k] < 0.0)
    {
      step[k] = -1;
      t_delta[k] = -1.0 / d[k];
      t_max[k] = (cell[k] - a[k]) / d[k];
    }
    else
    {
      step[k] = 0;
      t_delta[k] = t_max[k] = std::numeric_limits<double>::infinity ();
    }
  }
  // Every step moves one axis one cell towards the camera: at most the L1 distance, plus slack.
  const int limit = (camera - cell).cwiseAbs ().sum () + 3;
  for (int n = 0; n <= limit; ++n)
  {
    if (cell != dest)
    {
      const std::uint8_t s = grid.state (cell);
      if (s == kOccupied)
        return Sight::OCCLUDED_OCCUPIED;
      if (s == kUnknown && unknown_occludes)
        return Sight::OCCLUDED_UNKNOWN;
    }
    if (cell == camera)
      return Sight::SEEN;
    int k = 0;
    if (t_max[1] < t_max[k])
      k = 1;
    if (t_max[2] < t_max[k])
      k = 2;
    if (t_max[k] > t1)
      return Sight::SEEN; // leaves the grid: free beyond
    cell[k] += step[k];
    t_max[k] += t_delta[k];
  }
  return Sight::SEEN;
}

struct Sampled
{
  Eigen::Vector3f position;
  Eigen::Vector3f direction; // unit, target to camera
  float radius;
  float elevation;
};

} // namespace

Eigen::Isometry3f
pcl::NextBestViewPlanner::lookingAt (const Eigen::Vector3f& position, const Eigen::Vector3f& target,
                                     const Eigen::Vector3f& up)
{
  const Eigen::Vector3f z = (target - position).normalized ();
  // Image y (down) along −up made normal to the view; any normal when up is unknown or along z.
  Eigen::Vector3f y = -up + up.dot (z) * z;
  if (!(y.norm () > 1e-6f * std::max (up.norm (), 1.f)))
  {
    y = std::abs (z.z ()) < 0.9f ? Eigen::Vector3f (-Eigen::Vector3f::UnitZ ()) : Eigen::Vector3f::UnitY ();
    y -= y.dot (z) * z;
  }
  y.normalize ();
  const Eigen::Vector3f x = y.cross (z);
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity ();
  pose.linear ().col (0) = x;
  pose.linear ().col (1) = y;
  pose.linear ().col (2) = z;
  pose.translation () = position;
  return pose;
}

bool
pcl::NextBestViewPlanner::fail (const std::string& message)
{
  last_error_ = message;
  return grasp_envelope::reportError ("pcl::NextBestViewPlanner::compute", message);
}

bool
pcl::NextBestViewPlanner::compute (NextBestViewResult& result)
{
  last_error_.clear ();
  result = NextBestViewResult ();

  // ------------------------------------------------------------------ inputs
  if (!source_)
    return fail ("no occupancy source is set");
  if (!std::isfinite (resolution_) || !(resolution_ > 0.f))
    return fail ("the resolution must be positive and finite (got " + numberText (resolution_) + ")");
  if (blocking_.empty ())
    return fail ("no blocking cells are set: there is nothing for a view to observe");
  const float coordinate_limit = resolution_ * static_cast<float> (1 << 29);
  auto in_grid_range
    = [&] (const Eigen::Vector3f& p) { return (p.cwiseAbs ().array () < coordinate_limit).all (); };
  for (std::size_t i = 0; i < blocking_.size (); ++i)
    if (!blocking_[i].allFinite () || !in_grid_range (blocking_[i]))
      return fail ("blocking cell " + std::to_string (i) + " " + vectorText (blocking_[i])
                   + " is not finite or lies outside the grid's range");
  if (!target_.allFinite () || !in_grid_range (target_))
    return fail ("the target centre " + vectorText (target_) + " is not finite");
  if (!std::isfinite (min_depth_) || !std::isfinite (max_depth_) || !(min_depth_ > 0.f)
      || !(min_depth_ < max_depth_))
    return fail ("the sensor range must satisfy 0 < min < max (got [" + numberText (min_depth_) + ", "
                 + numberText (max_depth_) + "] m)");
  if (cone_half_angle_ != 0.f)
  {
    if (!std::isfinite (cone_half_angle_) || !(cone_half_angle_ > 0.f) || !(cone_half_angle_ < 0.5f * kPi))
      return fail ("the field-of-view half-angle must lie in (0, π/2) radians (got "
                   + numberText (cone_half_angle_) + ")");
  }
  else
  {
    std::string why;
    if (!intrinsics_.isValid (&why))
      return fail ("the camera intrinsics are invalid: " + why);
  }
  if (!up_.allFinite ())
    return fail ("the up vector " + vectorText (up_) + " is not finite");
  const bool has_up = up_.norm () > 0.f;
  if (!std::isfinite (min_elevation_) || min_elevation_ < -0.5f * kPi || !(min_elevation_ < 0.5f * kPi))
    return fail ("the minimum elevation must lie in [−π/2, π/2) radians (got " + numberText (min_elevation_)
                 + ")");
  for (std::size_t i = 0; i < current_.size (); ++i)
    if (!current_[i].allFinite () || !in_grid_range (current_[i]))
      return fail ("current camera position " + std::to_string (i) + " " + vectorText (current_[i])
                   + " is not finite");
  if (!std::isfinite (min_separation_) || min_separation_ < 0.f || min_separation_ > kPi)
    return fail ("the minimum view separation must lie in [0, π] radians (got " + numberText (min_separation_)
                 + ")");
  if (num_radii_ < 1)
    return fail ("the number of radii must be at least 1 (got " + std::to_string (num_radii_) + ")");
  if (num_directions_ < 1)
    return fail ("the number of directions must be at least 1 (got " + std::to_string (num_directions_)
                 + ")");
  if (top_k_ < 1)
    return fail ("top-k must be at least 1 (got " + std::to_string (top_k_) + ")");
  if (!std::isfinite (clearance_) || clearance_ < 0.f)
    return fail ("the camera clearance must be finite and ≥ 0 (got " + numberText (clearance_) + ")");

  const float R = resolution_;

  // ------------------------------------------------------------------ blocking cells, deduplicated
  std::map<std::array<int, 3>, std::size_t> cell_slot;
  std::vector<Eigen::Vector3i> cells;
  std::vector<std::vector<std::size_t>> cell_inputs; // indices of the inputs in each cell
  for (std::size_t i = 0; i < blocking_.size (); ++i)
  {
    const Eigen::Vector3i c = cellOf (blocking_[i], R);
    const auto ins = cell_slot.emplace (std::array<int, 3>{c.x (), c.y (), c.z ()}, cells.size ());
    if (ins.second)
    {
      cells.push_back (c);
      cell_inputs.emplace_back ();
    }
    cell_inputs[ins.first->second].push_back (i);
  }
  result.num_blocking_cells = cells.size ();

  // ------------------------------------------------------------------ candidates
  Eigen::Vector3f e3 = Eigen::Vector3f::UnitZ ();
  float sin_min = -1.f;
  if (has_up)
  {
    e3 = up_.normalized ();
    sin_min = std::sin (min_elevation_);
  }
  const Eigen::Vector3f e1
    = (std::abs (e3.x ()) < 0.9f ? Eigen::Vector3f::UnitX () : Eigen::Vector3f::UnitY ())
        .cross (e3)
        .normalized ();
  const Eigen::Vector3f e2 = e3.cross (e1);
  const float golden = kPi * (3.f - std::sqrt (5.f));
  std::vector<Sampled> samples;
  for (int r = 0; r < num_radii_; ++r)
  {
    const float radius = min_depth_ + (r + 0.5f) * (max_depth_ - min_depth_) / num_radii_;
    for (int i = 0; i < num_directions_; ++i)
    {
      // Fibonacci points, equal-area over the cap of admissible elevations.
      const float h = 1.f - (i + 0.5f) / num_directions_ * (1.f - sin_min);
      const float rho = std::sqrt (std::max (0.f, 1.f - h * h));
      const float phi = golden * i;
      const Eigen::Vector3f dir
        = (rho * std::cos (phi) * e1 + rho * std::sin (phi) * e2 + h * e3).normalized ();
      samples.push_back (
        {target_ + radius * dir, dir, radius, has_up ? std::asin (std::clamp (h, -1.f, 1.f)) : 0.f});
    }
  }
  result.num_candidates = samples.size ();

  // ------------------------------------------------------------------ the visibility grid
  // Every line of sight lies in the box of its ends; the source knows nothing outside its bounds.
  Eigen::AlignedBox3f reach (target_);
  for (const auto& s : samples)
    reach.extend (s.position);
  for (const auto& p : current_)
    reach.extend (p);
  for (const auto& c : cells)
    reach.extend ((c.cast<float> () + Eigen::Vector3f::Constant (0.5f)) * R);
  const Eigen::Vector3f margin = Eigen::Vector3f::Constant (clearance_ + 2.f * R);
  reach.min () -= margin;
  reach.max () += margin;
  const Eigen::AlignedBox3f bounds = source_->bounds ();
  VisibilityGrid grid;
  if (!bounds.isEmpty () && bounds.min ().allFinite () && bounds.max ().allFinite ())
  {
    const Eigen::AlignedBox3f box = reach.intersection (bounds);
    if (!box.isEmpty ())
    {
      const Eigen::Vector3f lo = box.min () / R - Eigen::Vector3f::Constant (0.5f);
      const Eigen::Vector3f hi = box.max () / R - Eigen::Vector3f::Constant (0.5f);
      const Eigen::Vector3i c0 = lo.array ().ceil ().cast<int> ();
      const Eigen::Vector3i c1 = hi.array ().floor ().cast<int> ();
      const Eigen::Vector3i dims = (c1 - c0 + Eigen::Vector3i::Ones ()).cwiseMax (0);
      const double n = static_cast<double> (dims.x ()) * dims.y () * dims.z ();
      if (n > static_cast<double> (max_grid_cells_))
      {
        std::ostringstream s;
        s << "the region the views cover, " << dims.x () * R << " × " << dims.y () * R << " × "
          << dims.z () * R << " m, needs " << static_cast<std::size_t> (n) << " cells at " << R
          << " m, more than the limit of " << max_grid_cells_
          << ": use a coarser resolution, a shorter range or a larger limit";
        return fail (s.str ());
      }
      std::string why;
      if (!grid.fetch (*source_, R, c0, c1, bounds, why))
        return fail (why);
    }
  }

  const bool unknown_occludes = unknown_visibility_ == UnknownVisibility::OCCLUDES;
  const float tan_cone = cone_half_angle_ > 0.f ? std::tan (cone_half_angle_) : 0.f;
  NextBestViewSightCounts& sights = result.sights;

  // Observes the blocking cells from a camera pose; fills seen (per distinct cell) when given.
  // Gives up (returns a count below at_least) as soon as at_least cells can no longer be seen.
  auto evaluate = [&] (const Eigen::Isometry3f& pose, std::vector<char>* seen, bool tally,
                       std::size_t at_least) -> std::size_t
  {
    const Eigen::Matrix3f Rt = pose.linear ().transpose ();
    const Eigen::Vector3f c = pose.translation ();
    std::size_t count = 0;
    if (seen)
      seen->assign (cells.size (), 0);
    for (std::size_t i = 0; i < cells.size (); ++i)
    {
      const Eigen::Vector3f q = (cells[i].cast<float> () + Eigen::Vector3f::Constant (0.5f)) * R;
      const Eigen::Vector3f p = Rt * (q - c);
      Sight sight = Sight::SEEN;
      if (p.z () < min_depth_ || p.z () > max_depth_)
        sight = Sight::OUT_OF_RANGE;
      else if (tan_cone > 0.f)
      {
        if (p.head<2> ().norm () > tan_cone * p.z ())
          sight = Sight::OUT_OF_VIEW;
      }
      else
      {
        float u = 0.f, v = 0.f;
        if (!intrinsics_.project (p, u, v) || u < -0.5f || v < -0.5f || u > intrinsics_.width - 0.5f
            || v > intrinsics_.height - 0.5f)
          sight = Sight::OUT_OF_VIEW;
      }
      if (sight == Sight::SEEN)
        sight = traceSight (grid, c, cells[i], R, unknown_occludes);
      if (tally)
        switch (sight)
        {
        case Sight::OUT_OF_RANGE:
          ++sights.out_of_range;
          break;
        case Sight::OUT_OF_VIEW:
          ++sights.out_of_view;
          break;
        case Sight::OCCLUDED_OCCUPIED:
          ++sights.occluded_occupied;
          break;
        case Sight::OCCLUDED_UNKNOWN:
          ++sights.occluded_unknown;
          break;
        case Sight::SEEN:
          ++sights.seen;
          break;
        }
      if (sight == Sight::SEEN)
      {
        ++count;
        if (seen)
          (*seen)[i] = 1;
      }
      else if (count + (cells.size () - i - 1) < at_least)
        return count;
    }
    return count;
  };

  auto separation_of = [&] (const Eigen::Vector3f& dir) -> float
  {
    float best = kPi;
    for (const auto& p : current_)
    {
      const Eigen::Vector3f v = p - target_;
      if (v.norm () > 0.f)
        best = std::min (best, std::acos (std::clamp (dir.dot (v.normalized ()), -1.f, 1.f)));
    }
    return best;
  };

  // A camera may stand in free space or outside the source's bounds, not in occupied or unknown space.
  auto camera_cell_state = [&] (const Eigen::Vector3f& c) -> std::uint8_t
  {
    std::uint8_t worst = grid.state (cellOf (c, R));
    if (clearance_ > 0.f)
    {
      const Eigen::Vector3i lo = cellOf (c - Eigen::Vector3f::Constant (clearance_), R);
      const Eigen::Vector3i hi = cellOf (c + Eigen::Vector3f::Constant (clearance_), R);
      for (int z = lo.z (); z <= hi.z (); ++z)
        for (int y = lo.y (); y <= hi.y (); ++y)
          for (int x = lo.x (); x <= hi.x (); ++x)
          {
            const Eigen::Vector3f cmin = Eigen::Vector3f (x, y, z) * R;
            const Eigen::Vector3f nearest = c.cwiseMax (cmin).cwiseMin (cmin + Eigen::Vector3f::Constant (R));
            if ((nearest - c).norm () <= clearance_)
              worst = std::max (worst, grid.state (Eigen::Vector3i (x, y, z)));
          }
    }
    return worst;
  };

  // ------------------------------------------------------------------ evaluation
  // A candidate that cannot reach the k-th best count so far cannot be ranked: its evaluation
  // stops early and it is left out (the counts of the ranked ones are exact).
  std::vector<NextBestViewCandidate> admissible;
  std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<std::size_t>> top_counts;
  for (std::size_t s = 0; s < samples.size (); ++s)
  {
    const Sampled& sample = samples[s];
    const std::uint8_t state = camera_cell_state (sample.position);
    if (state == kOccupied)
    {
      ++result.rejected_occupied;
      continue;
    }
    if (state == kUnknown)
    {
      ++result.rejected_unknown;
      continue;
    }
    NextBestViewCandidate c;
    c.separation = separation_of (sample.direction);
    if (!current_.empty () && c.separation < min_separation_)
    {
      ++result.rejected_separation;
      continue;
    }
    c.camera_to_map = lookingAt (sample.position, target_, up_);
    c.radius = sample.radius;
    c.elevation = sample.elevation;
    ++result.num_admissible;
    const std::size_t kth = top_counts.size () == static_cast<std::size_t> (top_k_) ? top_counts.top () : 0;
    c.observed = evaluate (c.camera_to_map, nullptr, true, kth);
    if (c.observed < kth)
      continue;
    top_counts.push (c.observed);
    if (top_counts.size () > static_cast<std::size_t> (top_k_))
      top_counts.pop ();
    c.observed_share = static_cast<float> (c.observed) / static_cast<float> (cells.size ());
    admissible.push_back (c);
  }

  for (const auto& p : current_)
  {
    NextBestViewCandidate c;
    c.radius = (p - target_).norm ();
    if (c.radius > 0.f)
    {
      c.camera_to_map = lookingAt (p, target_, up_);
      c.elevation = has_up ? std::asin (std::clamp ((p - target_).normalized ().dot (e3), -1.f, 1.f)) : 0.f;
      c.observed = evaluate (c.camera_to_map, nullptr, false, 0);
    }
    else
      c.camera_to_map.translation () = p;
    c.observed_share = static_cast<float> (c.observed) / static_cast<float> (cells.size ());
    result.current_views.push_back (c);
  }

  // ------------------------------------------------------------------ ranking
  std::vector<std::size_t> order (admissible.size ());
  std::iota (order.begin (), order.end (), std::size_t (0));
  std::stable_sort (order.begin (), order.end (),
                    [&] (std::size_t a, std::size_t b)
                    {
                      const auto& A = admissible[a];
                      const auto& B = admissible[b];
                      if (A.observed != B.observed)
                        return A.observed > B.observed;
                      if (A.separation != B.separation)
                        return A.separation > B.separation;
                      return A.radius < B.radius;
                    });
  for (std::size_t i = 0; i < order.size () && i < static_cast<std::size_t> (top_k_); ++i)
    result.ranked.push_back (admissible[order[i]]);

  if (result.num_admissible == 0)
  {
    std::ostringstream s;
    s << "none of the " << result.num_candidates
      << " candidate viewpoints is admissible: " << result.rejected_occupied << " lie in occupied cells, "
      << result.rejected_unknown << " in unknown space inside the map's bounds, "
      << result.rejected_separation << " closer to a current view than the minimum separation";
    result.reason = s.str ();
    return true;
  }
  result.best = admissible[order.front ()];
  if (result.best.observed == 0)
  {
    std::ostringstream s;
    s << "no admissible viewpoint (" << result.num_admissible << " of " << result.num_candidates
      << ") observes any of the " << cells.size () << " blocking cells: of their lines of sight, "
      << sights.occluded_occupied << " cross an occupied cell, " << sights.occluded_unknown
      << " an unknown cell, " << sights.out_of_view << " leave the field of view and " << sights.out_of_range
      << " the sensor range";
    if (sights.occluded_unknown > 0)
      s << "; unknown space hides them: counting the cells behind it as visible (unknown space transparent) "
           "may find a view";
    result.reason = s.str ();
    return true;
  }
  result.found = true;
  std::vector<char> seen;
  evaluate (result.best.camera_to_map, &seen, false, 0);
  for (std::size_t i = 0; i < cells.size (); ++i)
    if (seen[i])
      result.best_observed_cells.insert (result.best_observed_cells.end (), cell_inputs[i].begin (),
                                         cell_inputs[i].end ());
  std::sort (result.best_observed_cells.begin (), result.best_observed_cells.end ());
  return true;
}
