#include <pcl_grasp_envelope/common/primitive_shape.h>

const char*
pcl::primitiveShapeName (PrimitiveShape shape)
{
  return shape == PrimitiveShape::SPHERE ? "sphere" : "cylinder";
}

bool
pcl::parsePrimitiveShape (const std::string& name, PrimitiveShape& shape)
{
  if (name == "cylinder")
    shape = PrimitiveShape::CYLINDER;
  else if (name == "sphere")
    shape = PrimitiveShape::SPHERE;
  else
    return false;
  return true;
}
