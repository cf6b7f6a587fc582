#pragma once

#include <array>
#include <cstdint>

namespace pcl
{

/** \brief The color of object instance \a id wherever the library draws or writes instances
 * (meshes, clouds, the viewer): grey for 0 (the background), else hues spaced by the golden
 * angle, so that neighbouring ids get distinct colors however many there are. RGB, 0–255. */
std::array<std::uint8_t, 3> instanceColor (std::uint32_t id);

} // namespace pcl
