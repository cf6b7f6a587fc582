#include <pcl_grasp_envelope/tsdf/surface_distance.h>

#include <pcl/kdtree/kdtree_flann.h>

#include <algorithm>
#include <cmath>
#include <limits>

struct pcl::NearestVertexDistance::Impl
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr vertices{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
};

pcl::NearestVertexDistance::NearestVertexDistance () : impl_ (new Impl) {}
pcl::NearestVertexDistance::~NearestVertexDistance () = default;

void
pcl::NearestVertexDistance::setVertices (const std::vector<Eigen::Vector3f>& vertices)
{
  impl_->vertices.reset (new pcl::PointCloud<pcl::PointXYZ>);
  impl_->vertices->reserve (vertices.size ());
  for (const auto& v : vertices)
    impl_->vertices->push_back (pcl::PointXYZ (v.x (), v.y (), v.z ()));
  if (!impl_->vertices->empty ())
    impl_->tree.setInputCloud (impl_->vertices);
}

std::size_t
pcl::NearestVertexDistance::numVertices () const
{
  return impl_->vertices->size ();
}

bool
pcl::NearestVertexDistance::compute (const pcl::PointCloud<pcl::PointXYZ>& points,
                                     std::vector<float>& distances) const
{
  if (impl_->vertices->empty ())
    return false;
  const std::size_t first = distances.size ();
  std::vector<std::size_t> finite;
  finite.reserve (points.size ());
  for (std::size_t i = 0; i < points.size (); ++i)
    if (std::isfinite (points[i].x) && std::isfinite (points[i].y) && std::isfinite (points[i].z))
      finite.push_back (i);
  distances.resize (first + finite.size ());
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t> (finite.size ());
#pragma omp parallel
  {
    pcl::Indices index (1);
    std::vector<float> sq (1);
#pragma omp for schedule(static)
    for (std::ptrdiff_t j = 0; j < n; ++j)
    {
      impl_->tree.nearestKSearch (points[finite[j]], 1, index, sq);
      distances[first + j] = std::sqrt (sq[0]);
    }
  }
  return true;
}

float
pcl::medianOf (std::vector<float>& values)
{
  if (values.empty ())
    return std::numeric_limits<float>::quiet_NaN ();
  const std::size_t mid = values.size () / 2;
  std::nth_element (values.begin (), values.begin () + mid, values.end ());
  const float upper = values[mid];
  if (values.size () % 2 == 1)
    return upper;
  const float lower = *std::max_element (values.begin (), values.begin () + mid);
  return 0.5f * (lower + upper);
}
