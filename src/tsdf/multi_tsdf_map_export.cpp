#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/instance_palette.h>
#include <pcl_grasp_envelope/tsdf/multi_tsdf_map_export.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <filesystem>

namespace
{

using pcl::grasp_envelope::reportError;

/** Appends the welded marching-cubes mesh of \a volume, vertices colored \a color. */
void
appendColoredMesh (const pcl::SparseTSDFVolume::ConstPtr& volume, const std::array<std::uint8_t, 3>& color,
                   pcl::PointCloud<pcl::PointXYZRGBNormal>& vertices, std::vector<pcl::Vertices>& polygons)
{
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  std::vector<Eigen::Vector3f> v, n;
  std::vector<Eigen::Vector3i> t;
  mesher.getWeldedMesh (v, t, &n);
  const auto offset = static_cast<std::uint32_t> (vertices.size ());
  for (std::size_t i = 0; i < v.size (); ++i)
  {
    pcl::PointXYZRGBNormal p;
    p.getVector3fMap () = v[i];
    p.getNormalVector3fMap () = n[i];
    p.r = color[0];
    p.g = color[1];
    p.b = color[2];
    p.a = 255;
    p.curvature = 0.f;
    vertices.push_back (p);
  }
  for (const Eigen::Vector3i& tri : t)
  {
    pcl::Vertices poly;
    poly.vertices = {static_cast<pcl::index_t> (offset + static_cast<std::uint32_t> (tri[0])),
                     static_cast<pcl::index_t> (offset + static_cast<std::uint32_t> (tri[1])),
                     static_cast<pcl::index_t> (offset + static_cast<std::uint32_t> (tri[2]))};
    polygons.push_back (std::move (poly));
  }
}

void
finishMesh (pcl::PointCloud<pcl::PointXYZRGBNormal>& vertices, std::vector<pcl::Vertices>& polygons,
            pcl::PolygonMesh& mesh)
{
  vertices.width = static_cast<std::uint32_t> (vertices.size ());
  vertices.height = 1;
  pcl::toPCLPointCloud2 (vertices, mesh.cloud);
  mesh.polygons = std::move (polygons);
}

} // namespace

bool
pcl::getInstanceMesh (const MultiTSDFMap& map, std::uint32_t id, pcl::PolygonMesh& mesh, std::string* error)
{
  mesh = pcl::PolygonMesh ();
  const ObjectInstance::ConstPtr instance = map.getInstance (id);
  if (!instance)
    return reportError ("pcl::getInstanceMesh",
                        "no instance with id " + std::to_string (id) + " (the map has "
                          + std::to_string (map.numInstances ()) + ")",
                        error);
  pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  appendColoredMesh (instance->volume, instanceColor (id), vertices, polygons);
  finishMesh (vertices, polygons, mesh);
  return true;
}

void
pcl::getColoredMesh (const MultiTSDFMap& map, pcl::PolygonMesh& mesh, bool with_background)
{
  pcl::PointCloud<pcl::PointXYZRGBNormal> vertices;
  std::vector<pcl::Vertices> polygons;
  if (with_background)
    appendColoredMesh (map.getBackgroundVolume (), instanceColor (0), vertices, polygons);
  for (const std::uint32_t id : map.getInstanceIds ())
    appendColoredMesh (map.getInstance (id)->volume, instanceColor (id), vertices, polygons);
  finishMesh (vertices, polygons, mesh);
}

bool
pcl::saveColoredMesh (const MultiTSDFMap& map, const std::string& path, bool with_background,
                      std::string* error)
{
  pcl::PolygonMesh mesh;
  getColoredMesh (map, mesh, with_background);
  if (mesh.polygons.empty ())
    return reportError ("pcl::saveColoredMesh", "the map has no surface to write to " + path, error);
  return saveMesh (path, mesh, error);
}

bool
pcl::saveInstanceMeshes (const MultiTSDFMap& map, const std::string& directory, std::string* error)
{
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories (directory, ec);
  if (ec)
    return reportError ("pcl::saveInstanceMeshes",
                        "cannot create directory " + directory + ": " + ec.message (), error);
  for (const std::uint32_t id : map.getInstanceIds ())
  {
    pcl::PolygonMesh mesh;
    getInstanceMesh (map, id, mesh);
    const std::string path = (fs::path (directory) / ("instance_" + std::to_string (id) + ".ply")).string ();
    if (!saveMesh (path, mesh, error))
      return false;
  }
  return true;
}

bool
pcl::saveColoredSurface (const MultiTSDFMap& map, const std::string& path, std::string* error)
{
  constexpr const char* kWhere = "pcl::saveColoredSurface";
  pcl::PointCloud<pcl::PointXYZL> surface;
  map.getSurfaceCloud (surface);
  const std::uint32_t background_label = map.getParameters ().background_label;
  pcl::PointCloud<pcl::PointXYZRGB> colored;
  colored.reserve (surface.size ());
  for (const auto& p : surface)
  {
    const auto c = instanceColor (p.label == background_label ? 0 : p.label);
    pcl::PointXYZRGB q (c[0], c[1], c[2]);
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    colored.push_back (q);
  }
  colored.width = static_cast<std::uint32_t> (colored.size ());
  colored.height = 1;
  if (colored.empty ())
    return reportError (kWhere, "the map has no surface to write to " + path, error);
  const std::string ext = std::filesystem::path (path).extension ().string ();
  int rc = -1;
  if (ext == ".pcd")
    rc = pcl::io::savePCDFileBinary (path, colored);
  else if (ext == ".ply")
    rc = pcl::io::savePLYFileBinary (path, colored);
  else
    return reportError (kWhere, "unknown extension '" + ext + "' of " + path + " (use .pcd or .ply)", error);
  if (rc != 0)
    return reportError (kWhere, "cannot write " + path, error);
  return true;
}
