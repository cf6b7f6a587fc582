// TSDFTracker: coarse-to-fine robust Gauss–Newton camera tracking against a TSDF model, by
// point-to-plane ICP on the rendered model or by direct SDF alignment.
#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>
#include <pcl_grasp_envelope/tsdf/tsdf_tracker.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace
{

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN ();

// Depth discontinuities: a 2 × 2 block whose valid depths spread more than this share of their
// mean is not averaged into the coarser level (it would invent a surface between the two).
constexpr float kDownsampleSpread = 0.03f;

float
robustWeight (pcl::TSDFTrackingLoss loss, float r, float c)
{
  const float a = std::abs (r);
  if (loss == pcl::TSDFTrackingLoss::HUBER)
    return a <= c ? 1.f : c / a;
  if (a >= c)
    return 0.f;
  const float q = 1.f - (r / c) * (r / c);
  return q * q;
}

// Rotation angle of a rotation matrix, radians.
float
rotationAngle (const Eigen::Matrix3f& r)
{
  return Eigen::AngleAxisf (r).angle ();
}

std::string
formatMetres (double m)
{
  std::ostringstream s;
  s.precision (3);
  s << m * 1000.0 << " mm";
  return s.str ();
}

} // namespace

const char*
pcl::trackingStatusName (TSDFTrackingStatus status)
{
  switch (status)
  {
  case TSDFTrackingStatus::TRACKED:
    return "tracked";
  case TSDFTrackingStatus::FIRST_FRAME:
    return "first frame";
  case TSDFTrackingStatus::LOST_INVALID_FRAME:
    return "lost: invalid frame";
  case TSDFTrackingStatus::LOST_TOO_FEW_POINTS:
    return "lost: too few points";
  case TSDFTrackingStatus::LOST_RESIDUAL:
    return "lost: residual";
  case TSDFTrackingStatus::LOST_INLIERS:
    return "lost: inlier share";
  case TSDFTrackingStatus::LOST_MOTION:
    return "lost: motion jump";
  }
  return "unknown";
}

// One level of the frame's depth pyramid: its valid points in the camera frame.
struct pcl::TSDFTracker::Level
{
  std::vector<Eigen::Vector3f> points;
};

pcl::TSDFTracker::TSDFTracker (const Parameters& parameters)
{
  setParameters (parameters);
}

pcl::TSDFTracker::~TSDFTracker () = default;

void
pcl::TSDFTracker::setParameters (const Parameters& p)
{
  std::string why;
  if (p.pyramid_levels < 1 || p.pyramid_levels > 6)
    why = "the pyramid needs 1 to 6 levels";
  else if (p.pixel_step < 1 || p.pixel_step > 8)
    why = "the pixel step must lie in [1, 8]";
  else if (p.iterations.empty ()
           || std::any_of (p.iterations.begin (), p.iterations.end (), [] (int n) { return n < 1; }))
    why = "every level needs at least one iteration";
  else if (!(p.loss_scale > 0.f) || !(p.max_correspondence_distance > 0.f) || !(p.inlier_distance > 0.f)
           || !(p.max_residual > 0.f) || !(p.max_translation_jump > 0.f) || !(p.max_rotation_jump > 0.f))
    why = "the loss scale, distances and motion limits must be positive";
  else if (!(p.min_valid_share >= 0.f && p.min_valid_share <= 1.f)
           || !(p.min_inlier_share >= 0.f && p.min_inlier_share <= 1.f))
    why = "the valid and inlier shares must lie in [0, 1]";
  else if (!(p.min_depth >= 0.f) || !(p.max_depth > p.min_depth))
    why = "the depth range is empty";
  if (!why.empty ())
    throw pcl::BadArgumentException ("TSDFTracker: " + why, __FILE__, __func__, __LINE__);
  parameters_ = p;
}

void
pcl::TSDFTracker::setInputVolume (const SparseTSDFVolume::ConstPtr& volume)
{
  map_.reset ();
  volume_ = volume;
  synced_structure_ = ~std::uint64_t (0);
  syncModel ();
}

void
pcl::TSDFTracker::setInputMap (const MultiTSDFMap::ConstPtr& map)
{
  volume_.reset ();
  map_ = map;
  synced_structure_ = ~std::uint64_t (0);
  syncModel ();
}

void
pcl::TSDFTracker::setInitialPose (const Eigen::Isometry3f& camera_to_map)
{
  initial_pose_ = camera_to_map;
  reset ();
}

void
pcl::TSDFTracker::reset ()
{
  last_pose_ = previous_pose_ = initial_pose_;
  tracked_ = 0;
  frames_ = 0;
  consecutive_lost_ = 0;
  width_ = height_ = 0;
  last_error_.clear ();
}

void
pcl::TSDFTracker::syncModel ()
{
  // The volumes of a map change when instances are created or removed: rebuild the list (and
  // the raycaster's scene) then; block changes are re-meshed by SurfaceRaycaster::update().
  const std::uint64_t structure = map_ ? map_->structureVersion () : 0;
  if (structure == synced_structure_)
    return;
  synced_structure_ = structure;
  volumes_.clear ();
  if (map_)
  {
    for (std::uint32_t id : map_->getInstanceIds ())
      volumes_.push_back (map_->getInstance (id)->volume);
    volumes_.push_back (map_->getBackgroundVolume ());
  }
  else if (volume_)
    volumes_.push_back (volume_);
  if (!raycaster_)
    raycaster_.reset (new SurfaceRaycaster);
  raycaster_->clear ();
  for (std::size_t i = 0; i < volumes_.size (); ++i)
    raycaster_->addVolume (volumes_[i], static_cast<std::uint32_t> (i + 1));
}

bool
pcl::TSDFTracker::modelEmpty () const
{
  for (const auto& v : volumes_)
    if (v->numBlocks () > 0)
      return false;
  return true;
}

bool
pcl::TSDFTracker::lose (TSDFTrackingResult& result, TSDFTrackingStatus status, const std::string& reason)
{
  result.status = status;
  result.reason = reason;
  result.camera_to_map = result.predicted;
  ++consecutive_lost_;
  tracked_ = 0; // no velocity across a loss
  std::ostringstream message;
  message << "frame " << result.frame << " lost (" << trackingStatusName (status) << "): " << reason;
  return grasp_envelope::reportError ("pcl::TSDFTracker::track", message.str (), &last_error_);
}

bool
pcl::TSDFTracker::track (const ProjectiveFrame& frame, TSDFTrackingResult& result)
{
  Eigen::Isometry3f guess = last_pose_;
  if (parameters_.constant_velocity && tracked_ >= 2)
    guess = last_pose_ * (previous_pose_.inverse () * last_pose_);
  return run (frame, guess, false, result);
}

bool
pcl::TSDFTracker::track (const ProjectiveFrame& frame, const Eigen::Isometry3f& guess,
                         TSDFTrackingResult& result)
{
  return run (frame, guess, true, result);
}

bool
pcl::TSDFTracker::correspondence (const Eigen::Vector3f& x, float max_distance, float& r,
                                  Eigen::Vector3f& n) const
{
  if (parameters_.method == TSDFTrackingMethod::SDF)
  {
    for (const auto& v : volumes_)
    {
      float d;
      Eigen::Vector3f g;
      if (!v->getDistanceAndGradient (x, d, g))
        continue;
      // Outside the band the distance is clamped and its gradient says nothing.
      if (!(std::abs (d) < 0.9f * v->getTruncationDistance ()) || !(g.squaredNorm () > 0.01f))
        continue;
      r = d;
      n = g;
      return true;
    }
    return false;
  }
  const Eigen::Vector3f y = model_map_to_camera_ * x;
  float u, v;
  if (!model_intrinsics_.project (y, u, v))
    return false;
  const int iu = static_cast<int> (std::lround (u)), iv = static_cast<int> (std::lround (v));
  if (iu < 0 || iv < 0 || iu >= model_intrinsics_.width || iv >= model_intrinsics_.height)
    return false;
  const std::size_t i
    = static_cast<std::size_t> (iu) + static_cast<std::size_t> (model_intrinsics_.width) * iv;
  const Eigen::Vector3f& q = model_points_[i];
  if (!std::isfinite (q.x ()))
    return false;
  const Eigen::Vector3f d = x - q;
  if (!(d.squaredNorm () <= max_distance * max_distance))
    return false;
  n = model_normals_[i];
  r = n.dot (d);
  return true;
}

bool
pcl::TSDFTracker::step (const Level& level, float max_distance, Eigen::Isometry3f& pose,
                        std::size_t& matched) const
{
  // Normal equations of Σ w (r + J ξ)², J = [∂r/∂t, ∂r/∂ω] for x ← x + ω × x + t: 21 entries
  // of the upper triangle of JᵀWJ, 6 of JᵀWr, the count.
  double acc[28] = {0};
  const Eigen::Matrix3f R = pose.linear ();
  const Eigen::Vector3f t = pose.translation ();
  const long n = static_cast<long> (level.points.size ());
  const float c = parameters_.loss_scale;
#ifdef _OPENMP
  const int threads = parameters_.num_threads > 0 ? parameters_.num_threads : omp_get_max_threads ();
#pragma omp parallel for num_threads(threads) reduction(+ : acc[:28]) schedule(static)
#endif
  for (long i = 0; i < n; ++i)
  {
    const Eigen::Vector3f x = R * level.points[i] + t;
    float r;
    Eigen::Vector3f g;
    if (!correspondence (x, max_distance, r, g))
      continue;
    float w = robustWeight (parameters_.loss, r, c);
    if (parameters_.depth_weighting)
    {
      const float z = level.points[i].z ();
      w *= z > 1.f ? 1.f / (z * z) : 1.f;
    }
    if (!(w > 0.f))
      continue;
    const Eigen::Vector3f xg = x.cross (g);
    const float j[6] = {g.x (), g.y (), g.z (), xg.x (), xg.y (), xg.z ()};
    int k = 0;
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b)
        acc[k++] += static_cast<double> (w * j[a] * j[b]);
    for (int a = 0; a < 6; ++a)
      acc[21 + a] += static_cast<double> (w * j[a] * r);
    acc[27] += 1.0;
  }
  matched = static_cast<std::size_t> (acc[27]);
  if (matched < 12)
    return false;
  Eigen::Matrix<double, 6, 6> H;
  Eigen::Matrix<double, 6, 1> b;
  int k = 0;
  for (int a = 0; a < 6; ++a)
    for (int bb = a; bb < 6; ++bb)
      H (a, bb) = H (bb, a) = acc[k++];
  for (int a = 0; a < 6; ++a)
    b (a) = acc[21 + a];
  // A little damping keeps directions the surface does not constrain (a plane's slide) still.
  H.diagonal ().array () += 1e-6 * H.trace () + 1e-12;
  const Eigen::Matrix<double, 6, 1> xi = -H.ldlt ().solve (b);
  if (!xi.allFinite ())
    return false;
  const Eigen::Vector3f dt = xi.head<3> ().cast<float> ();
  const Eigen::Vector3f dw = xi.tail<3> ().cast<float> ();
  Eigen::Isometry3f delta = Eigen::Isometry3f::Identity ();
  const float angle = dw.norm ();
  if (angle > 0.f)
    delta.linear () = Eigen::AngleAxisf (angle, dw / angle).toRotationMatrix ();
  delta.translation () = dt;
  pose = delta * pose;
  // Re-orthonormalize against drift of the float products.
  pose.linear () = Eigen::Quaternionf (pose.linear ()).normalized ().toRotationMatrix ();
  return true;
}

void
pcl::TSDFTracker::evaluate (const Level& level, float max_distance, const Eigen::Isometry3f& pose,
                            std::size_t& matched, std::size_t& inliers, double& sum_squares) const
{
  double acc[3] = {0, 0, 0};
  const long n = static_cast<long> (level.points.size ());
  const float inlier = parameters_.inlier_distance;
#ifdef _OPENMP
  const int threads = parameters_.num_threads > 0 ? parameters_.num_threads : omp_get_max_threads ();
#pragma omp parallel for num_threads(threads) reduction(+ : acc[:3]) schedule(static)
#endif
  for (long i = 0; i < n; ++i)
  {
    float r;
    Eigen::Vector3f g;
    if (!correspondence (pose * level.points[i], max_distance, r, g))
      continue;
    acc[0] += 1.0;
    acc[1] += std::abs (r) < inlier ? 1.0 : 0.0;
    acc[2] += static_cast<double> (r) * r;
  }
  matched = static_cast<std::size_t> (acc[0]);
  inliers = static_cast<std::size_t> (acc[1]);
  sum_squares = acc[2];
}

bool
pcl::TSDFTracker::run (const ProjectiveFrame& frame, const Eigen::Isometry3f& guess, bool given,
                       TSDFTrackingResult& result)
{
  result = TSDFTrackingResult ();
  result.frame = frames_++;
  result.predicted = guess;
  result.camera_to_map = guess;
  if (volumes_.empty () && !volume_ && !map_)
  {
    result.reason = "no model: call setInputVolume() or setInputMap() first";
    return grasp_envelope::reportError ("pcl::TSDFTracker::track", result.reason, &last_error_);
  }
  syncModel ();

  // ------------------------------------------------------------------ the frame
  std::string why;
  if (!frame.isValid (&why))
    return lose (result, TSDFTrackingStatus::LOST_INVALID_FRAME, why);
  if (!guess.matrix ().allFinite ())
    return lose (result, TSDFTrackingStatus::LOST_INVALID_FRAME, "the predicted pose is not finite");
  if (width_ == 0)
  {
    width_ = frame.width;
    height_ = frame.height;
  }
  else if (frame.width != width_ || frame.height != height_)
    return lose (result, TSDFTrackingStatus::LOST_INVALID_FRAME,
                 "the frame is " + std::to_string (frame.width) + " x " + std::to_string (frame.height)
                   + " pixels, the tracked frames " + std::to_string (width_) + " x "
                   + std::to_string (height_));

  // Depth pyramid: range-filtered depth, then 2 × 2 means that do not straddle a discontinuity.
  const Parameters& P = parameters_;
  const int levels = P.pyramid_levels;
  std::vector<std::vector<float>> depth (levels);
  std::vector<CameraIntrinsics> intrinsics (levels);
  std::vector<Level> pyramid (levels);
  depth[0].resize (frame.numPixels ());
  std::size_t valid = 0;
  for (std::size_t i = 0; i < depth[0].size (); ++i)
  {
    const float z = frame.depth[i];
    const bool ok = std::isfinite (z) && z >= P.min_depth && z <= P.max_depth;
    depth[0][i] = ok ? z : kNaN;
    valid += ok;
  }
  intrinsics[0] = frame.intrinsics;
  result.valid_points = valid;
  const std::size_t min_valid = std::max<std::size_t> (
    100, static_cast<std::size_t> (std::ceil (P.min_valid_share * frame.numPixels ())));
  if (valid < min_valid)
    return lose (result, TSDFTrackingStatus::LOST_TOO_FEW_POINTS,
                 std::to_string (valid) + " valid depth pixels in range, fewer than the "
                   + std::to_string (min_valid) + " needed");
  for (int l = 1; l < levels; ++l)
  {
    const CameraIntrinsics& f = intrinsics[l - 1];
    CameraIntrinsics& k = intrinsics[l];
    k.width = f.width / 2;
    k.height = f.height / 2;
    k.fx = f.fx / 2.f;
    k.fy = f.fy / 2.f;
    k.cx = (f.cx + 0.5f) / 2.f - 0.5f;
    k.cy = (f.cy + 0.5f) / 2.f - 0.5f;
    depth[l].assign (static_cast<std::size_t> (k.width) * k.height, kNaN);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u)
      {
        float sum = 0.f, lo = std::numeric_limits<float>::infinity (), hi = 0.f;
        int count = 0;
        for (int dv = 0; dv < 2; ++dv)
          for (int du = 0; du < 2; ++du)
          {
            const float z = depth[l - 1][static_cast<std::size_t> (2 * u + du)
                                         + static_cast<std::size_t> (f.width) * (2 * v + dv)];
            if (!std::isfinite (z))
              continue;
            sum += z;
            lo = std::min (lo, z);
            hi = std::max (hi, z);
            ++count;
          }
        if (count >= 2 && hi - lo <= kDownsampleSpread * (sum / count))
          depth[l][static_cast<std::size_t> (u) + static_cast<std::size_t> (k.width) * v] = sum / count;
      }
  }
  for (int l = 0; l < levels; ++l)
  {
    const CameraIntrinsics& k = intrinsics[l];
    const int s = P.pixel_step;
    for (int v = 0; v < k.height; v += s)
      for (int u = 0; u < k.width; u += s)
      {
        const float z = depth[l][static_cast<std::size_t> (u) + static_cast<std::size_t> (k.width) * v];
        if (std::isfinite (z))
          pyramid[l].points.push_back (k.backProject (static_cast<float> (u), static_cast<float> (v), z));
      }
  }

  // ------------------------------------------------------------------ first frame
  if (modelEmpty ())
  {
    result.status = TSDFTrackingStatus::FIRST_FRAME;
    result.inlier_share = 1.f;
    previous_pose_ = last_pose_;
    last_pose_ = guess;
    tracked_ = 1;
    consecutive_lost_ = 0;
    last_error_.clear ();
    return true;
  }

  // ------------------------------------------------------------------ the model image
  if (P.method == TSDFTrackingMethod::POINT_TO_PLANE)
  {
    raycaster_->update ();
    std::vector<float> model_depth, normals;
    // At the resolution of the finest level's points: projective association needs no more.
    const float s = static_cast<float> (P.pixel_step);
    const CameraIntrinsics& k = frame.intrinsics;
    model_intrinsics_
      = CameraIntrinsics (k.fx / s, k.fy / s, (k.cx + 0.5f) / s - 0.5f, (k.cy + 0.5f) / s - 0.5f,
                          std::max (1, k.width / P.pixel_step), std::max (1, k.height / P.pixel_step));
    raycaster_->renderDepth (model_intrinsics_, guess, model_depth, &normals, nullptr,
                             P.max_depth + P.max_correspondence_distance);
    model_map_to_camera_ = guess.inverse ();
    model_points_.assign (model_depth.size (), Eigen::Vector3f::Constant (kNaN));
    model_normals_.assign (model_depth.size (), Eigen::Vector3f::Zero ());
    for (int v = 0; v < model_intrinsics_.height; ++v)
      for (int u = 0; u < model_intrinsics_.width; ++u)
      {
        const std::size_t i
          = static_cast<std::size_t> (u) + static_cast<std::size_t> (model_intrinsics_.width) * v;
        const float z = model_depth[i];
        if (!std::isfinite (z))
          continue;
        const Eigen::Vector3f nm (normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
        if (!nm.allFinite () || !(nm.squaredNorm () > 0.25f))
          continue;
        model_points_[i]
          = guess * model_intrinsics_.backProject (static_cast<float> (u), static_cast<float> (v), z);
        model_normals_[i] = nm.normalized ();
      }
  }

  // ------------------------------------------------------------------ coarse to fine
  Eigen::Isometry3f pose = guess;
  for (int l = levels - 1; l >= 0; --l)
  {
    const int iterations = P.iterations[std::min<std::size_t> (l, P.iterations.size () - 1)];
    const float max_distance = P.max_correspondence_distance * static_cast<float> (1 << l);
    for (int it = 0; it < iterations; ++it)
    {
      const Eigen::Isometry3f before = pose;
      std::size_t matched = 0;
      if (!step (pyramid[l], max_distance, pose, matched))
        break;
      ++result.iterations;
      const Eigen::Isometry3f change = before.inverse () * pose;
      if (change.translation ().norm () < 1e-5f && rotationAngle (change.linear ()) < 1e-5f)
        break;
    }
  }

  // ------------------------------------------------------------------ loss checks
  std::size_t matched = 0, inliers = 0;
  double sum_squares = 0.0;
  evaluate (pyramid[0], P.max_correspondence_distance, pose, matched, inliers, sum_squares);
  result.camera_to_map = pose;
  result.matched_points = matched;
  const std::size_t sampled = std::max<std::size_t> (1, pyramid[0].points.size ());
  result.inlier_share = static_cast<float> (inliers) / static_cast<float> (sampled);
  result.residual = matched > 0 ? static_cast<float> (std::sqrt (sum_squares / matched)) : 0.f;
  // A quarter of the fewest valid pixels, at the finest level's sampling.
  const std::size_t min_matched = std::max<std::size_t> (50, min_valid / (4 * P.pixel_step * P.pixel_step));
  if (matched < min_matched)
    return lose (result, TSDFTrackingStatus::LOST_TOO_FEW_POINTS,
                 std::to_string (matched) + " of " + std::to_string (sampled)
                   + " sampled points match the model, fewer than " + std::to_string (min_matched));
  if (result.residual > P.max_residual)
    return lose (result, TSDFTrackingStatus::LOST_RESIDUAL,
                 "RMS residual " + formatMetres (result.residual) + " exceeds "
                   + formatMetres (P.max_residual));
  if (result.inlier_share < P.min_inlier_share)
    return lose (result, TSDFTrackingStatus::LOST_INLIERS,
                 std::to_string (static_cast<int> (std::lround (100.f * result.inlier_share)))
                   + " % of the points are inliers, fewer than "
                   + std::to_string (static_cast<int> (std::lround (100.f * P.min_inlier_share))) + " %");
  const Eigen::Isometry3f jump = guess.inverse () * pose;
  const float grow = 1.f + static_cast<float> (std::min<std::size_t> (consecutive_lost_, 2));
  const float jump_t = jump.translation ().norm (), jump_r = rotationAngle (jump.linear ());
  if (jump_t > grow * P.max_translation_jump || jump_r > grow * P.max_rotation_jump)
  {
    std::ostringstream s;
    s.precision (3);
    s << "the pose found lies " << jump_t << " m and " << jump_r << " rad from the "
      << (given ? "given guess" : "prediction") << " (limits " << grow * P.max_translation_jump << " m, "
      << grow * P.max_rotation_jump << " rad)";
    return lose (result, TSDFTrackingStatus::LOST_MOTION, s.str ());
  }

  result.status = TSDFTrackingStatus::TRACKED;
  previous_pose_ = last_pose_;
  last_pose_ = pose;
  ++tracked_;
  consecutive_lost_ = 0;
  last_error_.clear ();
  return true;
}
