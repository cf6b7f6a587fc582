#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/pipeline/instance_primitive_fitting.h>

bool
pcl::fitInstancePrimitive (const MultiTSDFMap& map, std::uint32_t id, TargetPrimitive& primitive,
                           std::string* error, TargetPrimitiveFitting<pcl::PointXYZ>* fitting)
{
  constexpr const char* where = "pcl::fitInstancePrimitive";
  const ObjectInstance::ConstPtr instance = map.getInstance (id);
  if (!instance)
    return grasp_envelope::reportError (where,
                                        "no instance with id " + std::to_string (id) + " (the map has "
                                          + std::to_string (map.numInstances ()) + ")",
                                        error);
  TargetPrimitiveFitting<pcl::PointXYZ> own;
  TargetPrimitiveFitting<pcl::PointXYZ>& fit = fitting ? *fitting : own;
  pcl::PointCloud<pcl::PointXYZ>::Ptr surface (new pcl::PointCloud<pcl::PointXYZ>);
  map.getInstanceSurface (id, *surface);
  fit.setInputCloud (surface);
  PrimitiveShape shape;
  const std::string cls = instance->classLabel ();
  using Choice = TargetPrimitiveFitting<pcl::PointXYZ>::ShapeChoice;
  const Choice before = fit.getShape ();
  if (before == Choice::AUTOMATIC && !cls.empty () && shapeForClass (cls, shape))
    fit.setShape (shape == PrimitiveShape::SPHERE ? Choice::SPHERE : Choice::CYLINDER);
  const bool ok = fit.compute (primitive);
  fit.setShape (before);
  if (!ok)
    return grasp_envelope::reportError (where,
                                        "instance " + std::to_string (id) + " ("
                                          + std::to_string (surface->size ())
                                          + " surface points): " + fit.getLastError (),
                                        error);
  return true;
}
