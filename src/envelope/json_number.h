#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

// The shortest decimal that reads back as the same float, as a double, so that JSON and YAML
// files show 0.1, not 0.10000000149011612. Non-finite values pass through.
inline double
shortestDecimal (float v)
{
  if (!std::isfinite (v))
    return static_cast<double> (v);
  char buf[32];
  for (int precision = 6; precision <= 9; ++precision)
  {
    std::snprintf (buf, sizeof (buf), "%.*g", precision, static_cast<double> (v));
    if (std::strtof (buf, nullptr) == v)
      break;
  }
  return std::strtod (buf, nullptr);
}

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
