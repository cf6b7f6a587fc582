#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/pipeline/scene_model.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/conversions.h>

#include "scene_geometry.h"

bool
pcl::SceneModel::fail (const char* where, const std::string& message)
{
  return grasp_envelope::reportError (where, message, &last_error_);
}

void
pcl::grasp_envelope::detail::appendVolumeMesh (const SparseTSDFVolume::ConstPtr& volume, std::uint32_t label,
                                               const std::array<std::uint8_t, 3>& rgb,
                                               pcl::PointCloud<pcl::PointXYZRGBL>& vertices,
                                               std::vector<pcl::Vertices>& polygons)
{
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t);
  const auto base = static_cast<pcl::index_t> (vertices.size ());
  for (const auto& p : v)
  {
    pcl::PointXYZRGBL q;
    q.x = p.x ();
    q.y = p.y ();
    q.z = p.z ();
    q.r = rgb[0];
    q.g = rgb[1];
    q.b = rgb[2];
    q.a = 255;
    q.label = label;
    vertices.push_back (q);
  }
  for (const auto& tri : t)
  {
    pcl::Vertices poly;
    poly.vertices = {base + tri.x (), base + tri.y (), base + tri.z ()};
    polygons.push_back (std::move (poly));
  }
}

void
pcl::grasp_envelope::detail::setMesh (const pcl::PointCloud<pcl::PointXYZRGBL>& vertices,
                                      std::vector<pcl::Vertices>&& polygons, pcl::PolygonMesh& mesh)
{
  mesh = pcl::PolygonMesh ();
  pcl::toPCLPointCloud2 (vertices, mesh.cloud);
  mesh.polygons = std::move (polygons);
}

pcl::PipelineObject
pcl::grasp_envelope::detail::makePipelineObject (std::uint32_t id,
                                                 const pcl::PointCloud<pcl::PointXYZ>::Ptr& surface)
{
  PipelineObject o;
  o.id = id;
  o.surface = surface;
  o.bounds.setEmpty ();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero ();
  for (const auto& p : *o.surface)
  {
    o.bounds.extend (p.getVector3fMap ());
    sum += p.getVector3fMap ().cast<double> ();
  }
  if (!o.surface->empty ())
    o.centroid = (sum / static_cast<double> (o.surface->size ())).cast<float> ();
  return o;
}
