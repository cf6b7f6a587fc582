#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/simulation/indexed_triangle_mesh.h>

#include <pcl/conversions.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>

void
pcl::IndexedTriangleMesh::append (const IndexedTriangleMesh& other, const Eigen::Affine3f& t)
{
  const int offset = static_cast<int> (vertices.size ());
  vertices.reserve (vertices.size () + other.vertices.size ());
  for (const auto& v : other.vertices)
    vertices.push_back (t * v);
  triangles.reserve (triangles.size () + other.triangles.size ());
  for (const auto& tri : other.triangles)
    triangles.push_back (tri + Eigen::Vector3i::Constant (offset));
}

void
pcl::IndexedTriangleMesh::transform (const Eigen::Affine3f& t)
{
  for (auto& v : vertices)
    v = t * v;
}

std::pair<Eigen::Vector3f, Eigen::Vector3f>
pcl::IndexedTriangleMesh::bounds () const
{
  if (vertices.empty ())
    return {Eigen::Vector3f::Zero (), Eigen::Vector3f::Zero ()};
  Eigen::Vector3f lo = vertices.front (), hi = vertices.front ();
  for (const auto& v : vertices)
  {
    lo = lo.cwiseMin (v);
    hi = hi.cwiseMax (v);
  }
  return {lo, hi};
}

double
pcl::IndexedTriangleMesh::area () const
{
  double a = 0.0;
  for (const auto& t : triangles)
    a += 0.5
         * (vertices[t[1]] - vertices[t[0]]).cross (vertices[t[2]] - vertices[t[0]]).cast<double> ().norm ();
  return a;
}

pcl::IndexedTriangleMesh
pcl::grasp_envelope::mesh_primitives::box (const Eigen::Vector3f& size)
{
  IndexedTriangleMesh m;
  const Eigen::Vector3f h = 0.5f * size;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back ((i & 1) ? h.x () : -h.x (), (i & 2) ? h.y () : -h.y (),
                             (i & 4) ? h.z () : -h.z ());
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

pcl::IndexedTriangleMesh
pcl::grasp_envelope::mesh_primitives::lathe (const std::vector<Eigen::Vector2f>& profile, int segments)
{
  IndexedTriangleMesh m;
  if (profile.size () < 2 || segments < 3)
    return m;
  // One ring of vertices per profile point, a single vertex for points on the axis.
  std::vector<int> first (profile.size ());
  std::vector<bool> on_axis (profile.size ());
  for (std::size_t p = 0; p < profile.size (); ++p)
  {
    first[p] = static_cast<int> (m.vertices.size ());
    on_axis[p] = profile[p].x () <= 0.f;
    if (on_axis[p])
      m.vertices.emplace_back (0.f, 0.f, profile[p].y ());
    else
      for (int s = 0; s < segments; ++s)
      {
        const float a = 2.f * static_cast<float> (M_PI) * s / segments;
        m.vertices.emplace_back (profile[p].x () * std::cos (a), profile[p].x () * std::sin (a),
                                 profile[p].y ());
      }
  }
  auto idx = [&] (std::size_t p, int s) { return on_axis[p] ? first[p] : first[p] + (s % segments); };
  for (std::size_t p = 0; p + 1 < profile.size (); ++p)
    for (int s = 0; s < segments; ++s)
    {
      // Quad (p,s) (p,s+1) (p+1,s+1) (p+1,s): outward when the profile runs counter-clockwise.
      const int a = idx (p, s), b = idx (p, s + 1), c = idx (p + 1, s + 1), d = idx (p + 1, s);
      if (a != b)
        m.triangles.emplace_back (a, b, c);
      if (c != d)
        m.triangles.emplace_back (a, c, d);
    }
  return m;
}

pcl::IndexedTriangleMesh
pcl::grasp_envelope::mesh_primitives::cylinder (float radius, float height, int segments)
{
  return lathe ({{0.f, 0.f}, {radius, 0.f}, {radius, height}, {0.f, height}}, segments);
}

pcl::IndexedTriangleMesh
pcl::grasp_envelope::mesh_primitives::ellipsoid (const Eigen::Vector3f& radii, int slices, int stacks)
{
  std::vector<Eigen::Vector2f> profile;
  for (int i = 0; i <= stacks; ++i)
  {
    const float polar
      = static_cast<float> (M_PI) * (1.f - static_cast<float> (i) / stacks); // from the bottom
    profile.emplace_back (i == 0 || i == stacks ? 0.f : std::sin (polar), std::cos (polar));
  }
  IndexedTriangleMesh m = lathe (profile, slices);
  for (auto& v : m.vertices)
    v = v.cwiseProduct (radii);
  return m;
}

pcl::IndexedTriangleMesh
pcl::grasp_envelope::mesh_primitives::sphere (float radius, int slices, int stacks)
{
  return ellipsoid (Eigen::Vector3f::Constant (radius), slices, stacks);
}

pcl::IndexedTriangleMesh
pcl::grasp_envelope::mesh_primitives::torus (float major, float minor, float angle_begin, float angle_end,
                                             int ring_segments, int tube_segments)
{
  IndexedTriangleMesh m;
  const bool full = std::abs (angle_end - angle_begin) >= 2.f * static_cast<float> (M_PI) - 1e-6f;
  const int rings = full ? ring_segments : ring_segments + 1;
  for (int i = 0; i < rings; ++i)
  {
    const float a = angle_begin + (angle_end - angle_begin) * i / ring_segments;
    const Eigen::Vector3f radial (std::cos (a), std::sin (a), 0.f);
    for (int j = 0; j < tube_segments; ++j)
    {
      const float b = 2.f * static_cast<float> (M_PI) * j / tube_segments;
      m.vertices.push_back ((major + minor * std::cos (b)) * radial
                            + Eigen::Vector3f (0.f, 0.f, minor * std::sin (b)));
    }
  }
  const int steps = ring_segments;
  for (int i = 0; i < steps; ++i)
  {
    const int i1 = full ? (i + 1) % rings : i + 1;
    for (int j = 0; j < tube_segments; ++j)
    {
      const int j1 = (j + 1) % tube_segments;
      const int a = i * tube_segments + j, b = i1 * tube_segments + j, c = i1 * tube_segments + j1,
                d = i * tube_segments + j1;
      m.triangles.emplace_back (a, b, c);
      m.triangles.emplace_back (a, c, d);
    }
  }
  return m;
}

pcl::PolygonMesh
pcl::toPolygonMesh (const std::vector<const IndexedTriangleMesh*>& meshes,
                    const std::vector<std::array<std::uint8_t, 3>>& colors)
{
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  pcl::PolygonMesh out;
  for (std::size_t k = 0; k < meshes.size (); ++k)
  {
    const std::uint32_t offset = static_cast<std::uint32_t> (cloud.size ());
    const auto color = k < colors.size () ? colors[k] : std::array<std::uint8_t, 3>{200, 200, 200};
    for (const auto& v : meshes[k]->vertices)
    {
      pcl::PointXYZRGB p (color[0], color[1], color[2]);
      p.x = v.x ();
      p.y = v.y ();
      p.z = v.z ();
      cloud.push_back (p);
    }
    for (const auto& t : meshes[k]->triangles)
    {
      pcl::Vertices poly;
      for (int k = 0; k < 3; ++k)
        poly.vertices.push_back (static_cast<pcl::index_t> (offset + static_cast<std::uint32_t> (t[k])));
      out.polygons.push_back (poly);
    }
  }
  pcl::toPCLPointCloud2 (cloud, out.cloud);
  return out;
}

bool
pcl::fromPolygonMesh (const pcl::PolygonMesh& polygon_mesh, IndexedTriangleMesh& mesh, std::string* error)
{
  mesh = IndexedTriangleMesh ();
  bool has_xyz[3] = {false, false, false};
  for (const auto& f : polygon_mesh.cloud.fields)
    for (int k = 0; k < 3; ++k)
      if (f.name == std::string (1, static_cast<char> ('x' + k)))
        has_xyz[k] = true;
  if (!has_xyz[0] || !has_xyz[1] || !has_xyz[2])
    return grasp_envelope::reportError ("pcl::fromPolygonMesh", "the mesh's vertex cloud has no x y z fields",
                                        error);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  pcl::fromPCLPointCloud2 (polygon_mesh.cloud, cloud);
  for (const auto& p : cloud)
    mesh.vertices.emplace_back (p.x, p.y, p.z);
  for (const auto& poly : polygon_mesh.polygons)
  {
    for (auto i : poly.vertices)
      if (i < 0 || static_cast<std::size_t> (i) >= cloud.size ())
      {
        mesh = IndexedTriangleMesh ();
        return grasp_envelope::reportError ("pcl::fromPolygonMesh",
                                            "polygon vertex index " + std::to_string (i) + " out of range ("
                                              + std::to_string (cloud.size ()) + " vertices)",
                                            error);
      }
    for (std::size_t k = 1; k + 1 < poly.vertices.size (); ++k)
      mesh.triangles.emplace_back (poly.vertices[0], poly.vertices[k], poly.vertices[k + 1]);
  }
  return true;
}
