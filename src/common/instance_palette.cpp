#include <pcl_grasp_envelope/common/instance_palette.h>

#include <cmath>

std::array<std::uint8_t, 3>
pcl::instanceColor (std::uint32_t id)
{
  if (id == 0)
    return {160, 160, 160};
  const float h = std::fmod (static_cast<float> (id) * 0.61803398875f, 1.f) * 6.f;
  const float s = 0.65f, v = 0.9f;
  const int sector = static_cast<int> (h) % 6;
  const float frac = h - std::floor (h);
  const float p = v * (1 - s), q = v * (1 - s * frac), t = v * (1 - s * (1 - frac));
  const float rgb[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
  auto byte = [] (float c) { return static_cast<std::uint8_t> (std::lround (255.f * c)); };
  return {byte (rgb[sector][0]), byte (rgb[sector][1]), byte (rgb[sector][2])};
}
