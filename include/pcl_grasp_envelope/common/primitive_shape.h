#pragma once

#include <cstdint>
#include <string>

namespace pcl
{

/** \brief Shape of a grasp-envelope primitive: the cylindrical or the spherical shell of
 * gripper postures, and the shape fitted to a target object. */
enum class PrimitiveShape : std::uint8_t
{
  CYLINDER = 0, ///< cylindrical shell (d, α, h) around the object's axis
  SPHERE = 1    ///< spherical shell (r, φ, θ) around the object's centre
};

/** \brief "cylinder" or "sphere". */
const char* primitiveShapeName (PrimitiveShape shape);

/** \brief Parses "cylinder" / "sphere" (the names of primitiveShapeName()); false for anything
 * else, \a shape unchanged. */
bool parsePrimitiveShape (const std::string& name, PrimitiveShape& shape);

} // namespace pcl
