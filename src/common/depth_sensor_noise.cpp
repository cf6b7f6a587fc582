#include <pcl_grasp_envelope/common/depth_sensor_noise.h>

#include <algorithm>

float
pcl::DepthSensorNoise::sigma (float z, float fx) const
{
  switch (model)
  {
  case Model::STRUCTURED_LIGHT:
    return 0.0012f + 0.0019f * (z - 0.4f) * (z - 0.4f);
  case Model::ACTIVE_STEREO:
    return z * z * subpixel / (std::max (fx, 1.f) * std::max (baseline, 1e-3f));
  case Model::CONSTANT:
    break;
  }
  return constant_sigma;
}

bool
pcl::DepthSensorNoise::parseModel (const std::string& name, Model& model)
{
  if (name == "structured_light")
    model = Model::STRUCTURED_LIGHT;
  else if (name == "active_stereo")
    model = Model::ACTIVE_STEREO;
  else if (name == "constant")
    model = Model::CONSTANT;
  else
    return false;
  return true;
}
