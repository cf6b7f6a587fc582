// DepthViewOccupancySource's classification of a region, in named steps: collect the measured
// points, weigh each against the other views (hits and misses), label them by the objects'
// surfaces, measure the target bound, and classify the coarse cells (and, where a cell is not
// uniform, its fine cells) as occupied, free or unknown.
#include "depth_view_classification.h"

#include <pcl_grasp_envelope/common/cell_key.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

NearestPointGrid::NearestPointGrid (const std::vector<Eigen::Vector3f>& points, float cell) :
  cell_ (cell), points_ (points)
{
  for (std::uint32_t n = 0; n < points_.size (); ++n)
  {
    const Eigen::Vector3i c = (points_[n] / cell_).array ().floor ().cast<int> ();
    if (cellKeyInRange (c))
      grid_[packCellKey (c)].push_back (n);
  }
}

float
NearestPointGrid::distance (const Eigen::Vector3f& p, float radius) const
{
  float best2 = radius * radius;
  bool found = false;
  const Eigen::Vector3i lo = ((p.array () - radius) / cell_).floor ().cast<int> ();
  const Eigen::Vector3i hi = ((p.array () + radius) / cell_).floor ().cast<int> ();
  for (int i = lo.x (); i <= hi.x (); ++i)
    for (int j = lo.y (); j <= hi.y (); ++j)
      for (int k = lo.z (); k <= hi.z (); ++k)
      {
        const auto it = grid_.find (packCellKey (i, j, k));
        if (it == grid_.end ())
          continue;
        for (const std::uint32_t n : it->second)
        {
          const float d2 = (points_[n] - p).squaredNorm ();
          if (d2 <= best2)
          {
            best2 = d2;
            found = true;
          }
        }
      }
  return found ? std::sqrt (best2) : std::numeric_limits<float>::infinity ();
}

namespace
{

float
depthAt (const DepthView& v, int u, int w)
{
  const float d = v.depth[static_cast<std::size_t> (w) * v.intrinsics.width + u];
  return (d > 0.f && std::isfinite (d)) ? d : std::numeric_limits<float>::quiet_NaN ();
}

// The labelling surfaces as nearest-point grids: the target's, the other objects', the
// background's (id 0).
struct SurfaceGrids
{
  NearestPointGrid target, others, background;
};

class Classifier
{
public:
  Classifier (const DepthViewInputs& in, const Eigen::AlignedBox3f& region, float resolution, int subdivision,
              DepthViewOccupancySource::Classification& out) :
    in_ (in),
    p_ (in.parameters), region_ (region), res_ (resolution), sub_ (subdivision),
    fine_res_ (resolution / static_cast<float> (subdivision)), out_ (out)
  {
    for (const DepthView& v : in.views)
      to_camera_.push_back (v.camera_to_map.inverse ());
    out_.region = region;
    out_.resolution = resolution;
    out_.subdivision = subdivision;
  }

  void run ()
  {
    collectPoints ();
    weighEvidence (0.f);
    buildSurfaceGrids ();
    out_.target_bound = measureTargetBound ();
    // A ray passing a point by less than the views' own disagreement (the bound) does not say
    // the point is not there: weigh the evidence again with it.
    if (out_.target_bound > 0.f)
    {
      weighEvidence (out_.target_bound);
      buildSurfaceGrids ();
    }
    excludeBackgroundOnTarget (out_.target_bound);
    labelPoints (out_.target_bound);
    fillOccupiedFineCells ();
    classifyCells ();
    summarize ();
  }

private:
  float sigma (float z, std::size_t view) const { return p_.noise.sigma (z, in_.views[view].intrinsics.fx); }
  float solidDistance (const Eigen::Vector3f& p) const;
  float targetDistance (const Eigen::Vector3f& p, float radius) const
  {
    const float d = grids_.target.distance (p, radius);
    const float s = in_.has_solid ? solidDistance (p) : std::numeric_limits<float>::infinity ();
    return s <= radius ? std::min (d, s) : d;
  }
  bool inTargetShadow (const Eigen::Vector3f& centre) const;
  bool aboveSupport (const Eigen::Vector3f& p) const
  {
    return !in_.has_support || in_.support.head<3> ().dot (p) + in_.support[3] > in_.support_clearance;
  }
  void collectPoints ();
  void weighEvidence (float pose_margin);
  void weighPoint (MeasuredViewPoint& m, float pose_margin) const;
  void buildSurfaceGrids ();
  void excludeBackgroundOnTarget (float bound);
  float measureTargetBound () const;
  void labelPoints (float bound);
  CellLabel nearestSurfaceLabel (const Eigen::Vector3f& p, float bound, float& d_target) const;
  void fillOccupiedFineCells ();
  enum class Seen
  {
    FULL,    // the whole cube lies clearly in front of every ray through it
    NOTHING, // no ray reaches the cube
    PARTIAL
  };
  Seen viewSeesCube (std::size_t view, const Eigen::Vector3f& centre, float half) const;
  bool viewFreesFineCell (std::size_t view, const Eigen::Vector3f& centre, float half) const;
  bool unknownCountsAsTarget (const Eigen::Vector3f& centre) const;
  void classifyCells ();
  void classifyFine (const Eigen::Vector3i& coarse, bool occupied, CellLabel& label);
  void summarize ();

  const DepthViewInputs& in_;
  const DepthViewOccupancyParameters& p_;
  Eigen::AlignedBox3f region_;
  float res_;
  int sub_;
  float fine_res_;
  DepthViewOccupancySource::Classification& out_;
  std::vector<Eigen::Isometry3f> to_camera_;
  SurfaceGrids grids_;
  std::vector<Eigen::Vector3f> background_points_;
  tsl::robin_map<std::uint64_t, CellLabel, CellKeyHash> occupied_fine_; // kept points' fine cells
  std::size_t unknown_as_target_ = 0;
};

// Every measured pixel whose point lies in the region grown by one coarse cell.
void
Classifier::collectPoints ()
{
  Eigen::AlignedBox3f grown = region_;
  grown.min ().array () -= res_;
  grown.max ().array () += res_;
  out_.pixel_kind.assign (in_.views.size (), {});
  for (std::size_t k = 0; k < in_.views.size (); ++k)
  {
    const DepthView& v = in_.views[k];
    const CameraIntrinsics& K = v.intrinsics;
    out_.pixel_kind[k].assign (v.depth.size (), 0);
    for (int w = 0; w < K.height; ++w)
      for (int u = 0; u < K.width; ++u)
      {
        const float d = depthAt (v, u, w);
        if (!(d >= p_.min_depth && d <= p_.max_depth))
          continue;
        const Eigen::Vector3f p
          = v.camera_to_map * Eigen::Vector3f ((u - K.cx) * d / K.fx, (w - K.cy) * d / K.fy, d);
        if (!grown.contains (p))
          continue;
        MeasuredViewPoint m;
        m.p = p;
        m.view = static_cast<std::uint32_t> (k);
        m.pixel = static_cast<std::uint32_t> (w * K.width + u);
        m.label = CellLabel::BACKGROUND;
        m.uncertain_target = false;
        out_.points.push_back (m);
      }
  }
}

// Distance from the target's fitted solid (0 inside).
float
Classifier::solidDistance (const Eigen::Vector3f& p) const
{
  const Eigen::Vector3f l = in_.solid_pose.inverse () * p;
  if (in_.solid_shape == PrimitiveShape::SPHERE)
    return std::max (0.f, l.norm () - in_.solid_radius);
  const float radial = std::max (0.f, l.head<2> ().norm () - in_.solid_radius);
  const float axial = std::max (0.f, std::abs (l.z ()) - 0.5f * in_.solid_height);
  return std::sqrt (radial * radial + axial * axial);
}

// Some view measured a surface in front of the point, and in every such view that surface is a
// target point: the point is in the target's own occlusion shadow.
bool
Classifier::inTargetShadow (const Eigen::Vector3f& centre) const
{
  bool seen = false;
  for (std::size_t w = 0; w < in_.views.size (); ++w)
  {
    const DepthView& v = in_.views[w];
    const Eigen::Vector3f c = to_camera_[w] * centre;
    float uf, vf;
    if (!(c.z () > p_.min_depth) || !v.intrinsics.project (c, uf, vf))
      continue;
    const int u = static_cast<int> (std::floor (uf + 0.5f)), vv = static_cast<int> (std::floor (vf + 0.5f));
    if (u < 0 || vv < 0 || u >= v.intrinsics.width || vv >= v.intrinsics.height)
      continue;
    const std::size_t pixel = static_cast<std::size_t> (vv) * v.intrinsics.width + u;
    const float d = depthAt (v, u, vv);
    if (!(c.z () > d))
      continue; // no return, or the point lies in front of what this view measured
    if (out_.pixel_kind[w][pixel] != 1)
      return false;
    seen = true;
  }
  return seen;
}

// Hits and misses of one point in the other views: a view that measures it again within
// see_through_sigmas · σ (plus the pose margin) is a hit. A miss needs the rays around the point
// (see_through_radius pixels) all to measure clearly behind it, and no ray as far around as the
// pose margin spans in the image to measure it: a thin structure that a pose error moves beside
// the point's own ray is no evidence that the point is not there, while a mixed pixel floating
// off a depth edge is seen through by every ray that could be it.
void
Classifier::weighPoint (MeasuredViewPoint& m, float pose_margin) const
{
  m.hits = 1;
  m.misses = 0;
  const int r = std::max (0, p_.see_through_radius);
  for (std::size_t w = 0; w < in_.views.size (); ++w)
  {
    if (w == m.view)
      continue;
    const DepthView& v = in_.views[w];
    const Eigen::Vector3f c = to_camera_[w] * m.p;
    float uf, vf;
    if (!(c.z () > p_.min_depth) || !v.intrinsics.project (c, uf, vf))
      continue;
    const int wide = std::max (r, static_cast<int> (std::ceil (pose_margin * v.intrinsics.fx / c.z ())));
    const int u = static_cast<int> (std::floor (uf + 0.5f)), vv = static_cast<int> (std::floor (vf + 0.5f));
    if (u - wide < 0 || vv - wide < 0 || u + wide >= v.intrinsics.width || vv + wide >= v.intrinsics.height)
      continue;
    const float tau = p_.see_through_sigmas * sigma (c.z (), w) + pose_margin;
    if (std::abs (depthAt (v, u, vv) - c.z ()) <= tau)
    {
      ++m.hits;
      continue;
    }
    bool through = true;
    for (int dv = -r; dv <= r && through; ++dv)
      for (int du = -r; du <= r && through; ++du)
        through = depthAt (v, u + du, vv + dv) > c.z () + tau; // false for NaN
    for (int dv = -wide; dv <= wide && through; ++dv)
      for (int du = -wide; du <= wide && through; ++du)
        through = !(std::abs (depthAt (v, u + du, vv + dv) - c.z ()) <= tau);
    m.misses += through ? 1 : 0;
  }
  m.kept = m.hits * p_.log_odds_hit + m.misses * p_.log_odds_miss > 0.f;
}

void
Classifier::weighEvidence (float pose_margin)
{
  for (MeasuredViewPoint& m : out_.points)
    weighPoint (m, pose_margin);
}

void
Classifier::buildSurfaceGrids ()
{
  const float cell = std::max (p_.segment_reach, p_.max_target_bound);
  background_points_.clear ();
  std::vector<Eigen::Vector3f> others;
  for (const LabelledSurface& s : in_.surfaces)
  {
    if (s.id == in_.target_id && in_.target_id != 0)
      continue;
    auto& into = s.id == 0 ? background_points_ : others;
    into.insert (into.end (), s.points.begin (), s.points.end ());
  }
  std::vector<Eigen::Vector3f> target = in_.target_surface;
  if (target.empty ())
    for (const LabelledSurface& s : in_.surfaces)
      if (s.id == in_.target_id && in_.target_id != 0)
        target.insert (target.end (), s.points.begin (), s.points.end ());
  // Points labelled as another object in their own image stand for that object too.
  for (const MeasuredViewPoint& m : out_.points)
  {
    const DepthView& v = in_.views[m.view];
    if (m.kept && !v.labels.empty () && v.labels[m.pixel] != 0 && v.labels[m.pixel] != in_.target_id)
      others.push_back (m.p);
  }
  grids_.target = NearestPointGrid (target, cell);
  grids_.others = NearestPointGrid (others, cell);
  grids_.background = NearestPointGrid (background_points_, cell);
}

// The fused surface within the target bound of the target's solid that no object claims is the
// target's own (a rim or a handle the segment missed), not a background that competes with it.
void
Classifier::excludeBackgroundOnTarget (float bound)
{
  if (!in_.has_solid)
    return;
  std::vector<Eigen::Vector3f> kept;
  for (const Eigen::Vector3f& q : background_points_)
    if (!aboveSupport (q) || solidDistance (q) > bound)
      kept.push_back (q);
  grids_.background = NearestPointGrid (kept, std::max (p_.segment_reach, p_.max_target_bound));
}

// δ: per view, the 90th percentile of the distances of its points nearest the target's surface
// (within segment_reach) to that surface; the largest over the views with enough such points,
// at least free_space_sigmas · σ at the target's median depth, at most max_target_bound.
float
Classifier::measureTargetBound () const
{
  if (grids_.target.empty ())
    return 0.f;
  std::vector<std::vector<float>> per_view (in_.views.size ());
  std::vector<float> depths;
  for (const MeasuredViewPoint& m : out_.points)
  {
    if (!m.kept)
      continue;
    const float dt = grids_.target.distance (m.p, p_.segment_reach);
    if (!std::isfinite (dt) || !aboveSupport (m.p))
      continue;
    if (grids_.others.distance (m.p, dt) < dt || grids_.background.distance (m.p, dt) < dt)
      continue;
    per_view[m.view].push_back (dt);
    depths.push_back ((to_camera_[m.view] * m.p).z ());
  }
  float bound = 0.f;
  for (auto& d : per_view)
  {
    if (d.size () < 20)
      continue;
    const std::size_t at = (d.size () * 9) / 10;
    std::nth_element (d.begin (), d.begin () + static_cast<std::ptrdiff_t> (at), d.end ());
    bound = std::max (bound, d[at]);
  }
  if (!depths.empty ())
  {
    std::nth_element (depths.begin (), depths.begin () + static_cast<std::ptrdiff_t> (depths.size () / 2),
                      depths.end ());
    bound
      = std::max (bound, p_.free_space_sigmas
                           * p_.noise.sigma (depths[depths.size () / 2], in_.views.front ().intrinsics.fx));
  }
  return std::min (bound, p_.max_target_bound);
}

// The label the surfaces give a point: the target within the bound, another object or the
// background within segment_reach, whichever surface is nearest; FREE when none is near.
CellLabel
Classifier::nearestSurfaceLabel (const Eigen::Vector3f& p, float bound, float& d_target) const
{
  const float reach = std::max (bound, p_.segment_reach);
  d_target = targetDistance (p, reach);
  const float d_other = grids_.others.distance (p, reach);
  const float d_background = grids_.background.distance (p, reach);
  const float d_competitor = std::min (d_other, d_background);
  // Within the bound the nearer surface wins; farther, up to segment_reach, the target takes
  // what no other surface is near at all.
  if (aboveSupport (p)
      && ((d_target <= bound && d_target <= d_competitor)
          || (d_target <= p_.segment_reach && !(d_competitor <= p_.segment_reach))))
    return CellLabel::TARGET;
  if (d_other <= p_.segment_reach && d_other <= d_background)
    return CellLabel::OTHER_OBJECT;
  if (d_background <= p_.segment_reach)
    return CellLabel::BACKGROUND;
  return CellLabel::FREE;
}

void
Classifier::labelPoints (float bound)
{
  for (MeasuredViewPoint& m : out_.points)
  {
    const DepthView& v = in_.views[m.view];
    const std::uint32_t own = v.labels.empty () ? 0 : v.labels[m.pixel];
    if (in_.target_id != 0 && own == in_.target_id)
      m.label = CellLabel::TARGET;
    else
    {
      float d_target;
      const CellLabel by_surface = nearestSurfaceLabel (m.p, bound, d_target);
      if (by_surface == CellLabel::TARGET)
      {
        m.label = CellLabel::TARGET;
        m.uncertain_target = !v.labels.empty ();
      }
      else if (by_surface != CellLabel::FREE)
        m.label = by_surface;
      else
        m.label = own != 0 ? CellLabel::OTHER_OBJECT : CellLabel::BACKGROUND;
    }
    if (region_.contains (m.p))
      out_.pixel_kind[m.view][m.pixel] = m.label == CellLabel::TARGET ? 1 : 2;
  }
}

void
Classifier::fillOccupiedFineCells ()
{
  for (const MeasuredViewPoint& m : out_.points)
  {
    if (!m.kept)
      continue;
    const Eigen::Vector3i f = (m.p / fine_res_).array ().floor ().cast<int> ();
    if (!cellKeyInRange (f))
      continue;
    auto [it, inserted] = occupied_fine_.try_emplace (packCellKey (f), m.label);
    if (!inserted && static_cast<int> (m.label) > static_cast<int> (it->second))
      it.value () = m.label; // TARGET > OTHER_OBJECT > BACKGROUND
  }
}

// How view \a view sees an axis-aligned cube (map frame): FULL when the cube lies wholly in
// its image and every ray through the cube's footprint measures more than free_space_sigmas · σ
// beyond the cube's far corner; NOTHING when no ray of the footprint reaches the cube.
Classifier::Seen
Classifier::viewSeesCube (std::size_t view, const Eigen::Vector3f& centre, float half) const
{
  const DepthView& v = in_.views[view];
  const CameraIntrinsics& K = v.intrinsics;
  float z_lo = std::numeric_limits<float>::infinity (), z_hi = -z_lo;
  float u_lo = z_lo, u_hi = -z_lo, v_lo = z_lo, v_hi = -z_lo;
  for (int c = 0; c < 8; ++c)
  {
    const Eigen::Vector3f corner
      = to_camera_[view]
        * (centre + Eigen::Vector3f ((c & 1) ? half : -half, (c & 2) ? half : -half, (c & 4) ? half : -half));
    if (!(corner.z () > p_.min_depth))
      return Seen::PARTIAL; // the cube reaches the camera's near plane: judged per fine cell
    z_lo = std::min (z_lo, corner.z ());
    z_hi = std::max (z_hi, corner.z ());
    const float u = K.fx * corner.x () / corner.z () + K.cx, w = K.fy * corner.y () / corner.z () + K.cy;
    u_lo = std::min (u_lo, u);
    u_hi = std::max (u_hi, u);
    v_lo = std::min (v_lo, w);
    v_hi = std::max (v_hi, w);
  }
  const int u0 = static_cast<int> (std::floor (u_lo + 0.5f)),
            u1 = static_cast<int> (std::floor (u_hi + 0.5f));
  const int v0 = static_cast<int> (std::floor (v_lo + 0.5f)),
            v1 = static_cast<int> (std::floor (v_hi + 0.5f));
  const bool inside = u0 >= 0 && v0 >= 0 && u1 < K.width && v1 < K.height;
  const int cu0 = std::max (u0, 0), cv0 = std::max (v0, 0), cu1 = std::min (u1, K.width - 1),
            cv1 = std::min (v1, K.height - 1);
  if (cu0 > cu1 || cv0 > cv1)
    return Seen::NOTHING;
  bool all_through = inside, any_reaches = false;
  for (int w = cv0; w <= cv1; ++w)
    for (int u = cu0; u <= cu1; ++u)
    {
      const float d = depthAt (v, u, w);
      const bool through = d > z_hi + p_.free_space_sigmas * sigma (d, view);
      all_through = all_through && through;
      any_reaches = any_reaches || d > z_lo;
    }
  if (all_through)
    return Seen::FULL;
  return any_reaches ? Seen::PARTIAL : Seen::NOTHING;
}

// Whether view \a view certifies a fine cube free: some ray of the view passes through the cube
// (any part of it: OctoMap's rule, at the fine cells' size) and measures its surface more than
// free_space_sigmas · σ beyond the point where it leaves the cube. Fine cells are about as
// small as the rays are apart, so a cube may fall between four rays that all pass it: the cube
// is grown by half the rays' spacing at its depth (free to the sensor's resolution).
bool
Classifier::viewFreesFineCell (std::size_t view, const Eigen::Vector3f& centre, float half) const
{
  const DepthView& v = in_.views[view];
  const CameraIntrinsics& K = v.intrinsics;
  const Eigen::Vector3f c = to_camera_[view] * centre;
  if (!(c.z () > p_.min_depth))
    return false;
  half += 0.5f * c.z () / std::max (K.fx, K.fy);
  const float reach = 1.7320508f * half;
  if (!(c.z () - reach > p_.min_depth))
    return false;
  const float uc = K.fx * c.x () / c.z () + K.cx, vc = K.fy * c.y () / c.z () + K.cy;
  const float radius_px = reach * K.fx / (c.z () - reach); // rays that may meet the cube
  const int u0 = std::max (0, static_cast<int> (std::ceil (uc - radius_px)));
  const int u1 = std::min (K.width - 1, static_cast<int> (std::floor (uc + radius_px)));
  const int v0 = std::max (0, static_cast<int> (std::ceil (vc - radius_px)));
  const int v1 = std::min (K.height - 1, static_cast<int> (std::floor (vc + radius_px)));
  // The cube in the camera frame is an oriented box: test rays against it in its own axes.
  const Eigen::Matrix3f to_cube = to_camera_[view].linear ().transpose (); // camera → map axes
  const Eigen::Vector3f origin = -(to_cube * c);                           // the eye, cube-centred
  for (int w = v0; w <= v1; ++w)
    for (int u = u0; u <= u1; ++u)
    {
      const float d = depthAt (v, u, w);
      if (!(d > 0.f))
        continue;
      const Eigen::Vector3f dir = to_cube * Eigen::Vector3f ((u - K.cx) / K.fx, (w - K.cy) / K.fy, 1.f);
      float t_in = 0.f, t_out = std::numeric_limits<float>::infinity ();
      for (int a = 0; a < 3 && t_in <= t_out; ++a)
      {
        if (std::abs (dir[a]) < 1e-9f)
        {
          if (std::abs (origin[a]) > half)
            t_out = -1.f;
          continue;
        }
        float t0 = (-half - origin[a]) / dir[a], t1 = (half - origin[a]) / dir[a];
        if (t0 > t1)
          std::swap (t0, t1);
        t_in = std::max (t_in, t0);
        t_out = std::min (t_out, t1);
      }
      // t is the camera depth along this ray (its direction has z = 1 in the camera frame).
      if (t_in <= t_out && d > t_out + p_.free_space_sigmas * sigma (d, view))
        return true;
    }
  return false;
}

// Unknown space within the target bound of the target's surface, nearer it than any other
// object's and above the support, is where the target's surface may really be.
bool
Classifier::unknownCountsAsTarget (const Eigen::Vector3f& centre) const
{
  if (!aboveSupport (centre))
    return false;
  const float bound = out_.target_bound;
  const float dt = grids_.target.distance (centre, bound);
  if (std::isfinite (dt) && !(grids_.others.distance (centre, dt) < dt)
      && !(grids_.background.distance (centre, dt) < dt))
    return true;
  // Inside the solid (within the bound): the hidden side, where the views saw only the target.
  return in_.has_solid && solidDistance (centre) <= bound && inTargetShadow (centre);
}

// The fine cells of one coarse cell: occupied where kept points lie, free where a view
// certifies it, unknown (or target, within the bound) otherwise. The coarse cell's label is
// the highest of its fine cells' (TARGET > OTHER > BACKGROUND > UNKNOWN); FREE when all are.
void
Classifier::classifyFine (const Eigen::Vector3i& coarse, bool occupied, CellLabel& label)
{
  const std::uint32_t first = static_cast<std::uint32_t> (out_.fine.size ());
  const float half = 0.5f * fine_res_;
  label = CellLabel::FREE;
  for (int k = 0; k < sub_; ++k)
    for (int j = 0; j < sub_; ++j)
      for (int i = 0; i < sub_; ++i)
      {
        const Eigen::Vector3i f = coarse * sub_ + Eigen::Vector3i (i, j, k);
        const Eigen::Vector3f centre = (f.cast<float> ().array () + 0.5f) * fine_res_;
        CellLabel l = CellLabel::FREE;
        if (occupied)
        {
          const auto it = occupied_fine_.find (packCellKey (f));
          if (it != occupied_fine_.end ())
            l = it->second;
        }
        if (l == CellLabel::FREE)
        {
          bool free = false;
          for (std::size_t view = 0; view < in_.views.size () && !free; ++view)
            free = viewFreesFineCell (view, centre, half);
          if (!free)
          {
            l = unknownCountsAsTarget (centre) ? CellLabel::TARGET : CellLabel::UNKNOWN;
            unknown_as_target_ += l == CellLabel::TARGET ? 1 : 0;
          }
        }
        if (l == CellLabel::FREE)
          continue;
        out_.fine.push_back ({f, l});
        if (static_cast<int> (l) > static_cast<int> (label))
          label = l;
      }
  const std::size_t all = static_cast<std::size_t> (sub_) * sub_ * sub_;
  bool uniform = out_.fine.size () - first == all;
  for (std::size_t n = first; uniform && n < out_.fine.size (); ++n)
    uniform = out_.fine[n].label == label;
  if (uniform || label == CellLabel::FREE)
    out_.fine.resize (first);
  if (label != CellLabel::FREE)
    out_.coarse[packCellKey (coarse)] = {label, first, static_cast<std::uint32_t> (out_.fine.size ())};
}

void
Classifier::classifyCells ()
{
  tsl::robin_map<std::uint64_t, char, CellKeyHash> occupied_coarse;
  for (const auto& [key, label] : occupied_fine_)
  {
    const Eigen::Vector3i f = unpackCellKey (key);
    const Eigen::Vector3i c (f.x () >= 0 ? f.x () / sub_ : -((-f.x () - 1) / sub_) - 1,
                             f.y () >= 0 ? f.y () / sub_ : -((-f.y () - 1) / sub_) - 1,
                             f.z () >= 0 ? f.z () / sub_ : -((-f.z () - 1) / sub_) - 1);
    occupied_coarse[packCellKey (c)] = 1;
  }
  const Eigen::Vector3i lo
    = (region_.min () / res_ - Eigen::Vector3f::Constant (0.5f)).array ().ceil ().cast<int> ();
  const Eigen::Vector3i hi
    = (region_.max () / res_ - Eigen::Vector3f::Constant (0.5f)).array ().floor ().cast<int> ();
  const float half = 0.5f * res_;
  const float near_target = out_.target_bound + 0.8660254f * res_;
  for (int k = lo.z (); k <= hi.z (); ++k)
    for (int j = lo.y (); j <= hi.y (); ++j)
      for (int i = lo.x (); i <= hi.x (); ++i)
      {
        const Eigen::Vector3i c (i, j, k);
        if (!cellKeyInRange (c))
          continue;
        const Eigen::Vector3f centre = (c.cast<float> ().array () + 0.5f) * res_;
        CellLabel label;
        if (occupied_coarse.count (packCellKey (c)))
        {
          classifyFine (c, true, label);
          continue;
        }
        bool any_partial = false, full = false;
        for (std::size_t view = 0; view < in_.views.size () && !full; ++view)
        {
          const Seen s = viewSeesCube (view, centre, half);
          full = s == Seen::FULL;
          any_partial = any_partial || s == Seen::PARTIAL;
        }
        if (full)
          continue;
        const bool by_target = std::isfinite (targetDistance (centre, near_target));
        if (any_partial || by_target)
          classifyFine (c, false, label);
        else
          out_.coarse[packCellKey (c)] = {CellLabel::UNKNOWN, 0, 0};
      }
}

void
Classifier::summarize ()
{
  DepthViewOccupancySource::Statistics& s = out_.statistics;
  s = DepthViewOccupancySource::Statistics ();
  for (const MeasuredViewPoint& m : out_.points)
  {
    if (!region_.contains (m.p))
      continue;
    ++s.points;
    s.discounted += m.kept ? 0 : 1;
    s.target_points += (m.kept && m.label == CellLabel::TARGET && !m.uncertain_target) ? 1 : 0;
    s.target_uncertain += (m.kept && m.uncertain_target) ? 1 : 0;
  }
  s.unknown_as_target = unknown_as_target_;
  s.target_bound = out_.target_bound;
  s.coarse_cells = out_.coarse.size ();
  s.fine_cells = out_.fine.size ();
}

} // namespace

void
classifyDepthViews (const DepthViewInputs& in, const Eigen::AlignedBox3f& region, float resolution,
                    int subdivision, DepthViewOccupancySource::Classification& out)
{
  out = DepthViewOccupancySource::Classification ();
  Classifier (in, region, resolution, subdivision, out).run ();
}

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
