#include <pcl_grasp_envelope/envelope/sample_grid.h>

#include <pcl/exceptions.h>

#include <algorithm>
#include <cmath>

namespace
{

float
roundDown (float v, float step)
{
  return step * std::floor (v / step + 1e-4f);
}

float
roundUp (float v, float step)
{
  return step * std::ceil (v / step - 1e-4f);
}

} // namespace

pcl::GraspEnvelopePrimitive
pcl::fitSampleGrid (PrimitiveShape shape, float radius, float height, const GripperModel& gripper)
{
  if (!(std::isfinite (radius) && radius > 0.f))
    throw pcl::BadArgumentException ("fitSampleGrid: target radius must be positive and finite", __FILE__,
                                     "fitSampleGrid", __LINE__);
  if (shape == PrimitiveShape::CYLINDER && !(std::isfinite (height) && height > 0.f))
    throw pcl::BadArgumentException ("fitSampleGrid: cylinder height must be positive and finite", __FILE__,
                                     "fitSampleGrid", __LINE__);
  constexpr float step = 0.005f;
  // The finger sweep's farthest point along the approach axis (gripper z) from the palm face.
  const float reach = std::max (gripper.boundingBox ().max ().z (), step);
  const float near = roundDown (radius + step, step);
  const float far = std::max (roundUp (radius + reach, step), near + step);
  if (shape == PrimitiveShape::SPHERE)
    return GraspEnvelopePrimitive::sphere (near, far);
  const float half = std::max (roundUp (0.5f * height, step), step);
  return GraspEnvelopePrimitive::cylinder (near, far, 15, 100, -half, half, 7);
}
