#include <pcl_grasp_envelope/common/cell_key.h>
#include <pcl_grasp_envelope/tsdf/surface_raycaster.h>

#include <pcl/exceptions.h>

#include <tsl/robin_map.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <omp.h>

struct pcl::SurfaceRaycaster::Entry
{
  SparseTSDFVolume::ConstPtr volume;
  TSDFMesher mesher;
  std::uint32_t user_id = 0;
  std::uint64_t synced_generation = 0;
  // Block key → Embree geometry id of its mesh (Method::ZBUFFER: unused, kept 0), for the
  // blocks whose mesh has triangles.
  tsl::robin_map<std::uint64_t, std::uint32_t, grasp_envelope::CellKeyHash> geometries;
};

namespace
{

// One block mesh to draw: its triangles, the user id of its volume and the bounding box of
// its vertices (map frame).
struct DrawBlock
{
  const pcl::TSDFBlockMesh* mesh = nullptr;
  std::uint32_t user_id = 0;
  Eigen::Vector3f lo, hi;
};

// Per-thread scratch of the z-buffer (reused between calls).
struct ZBufferScratch
{
  std::vector<float> z;             // per pixel: nearest depth so far
  std::vector<std::uint32_t> block; // per pixel: index of the winning triangle's block
  std::vector<float> normal;        // per pixel: that triangle's normal (camera frame, not unit)
  std::vector<float> xs, ys;        // per column / row: the ray direction's x / y (z = 1)
  std::vector<int> rect;            // per block: u0, u1, v0, v1 (inclusive), pixels
  std::vector<float> zmin;          // per block: smallest depth of its box
  std::vector<std::uint32_t> order; // visible blocks, nearest first
};

} // namespace

struct pcl::SurfaceRaycaster::DrawList
{
  std::vector<DrawBlock> blocks;
};

pcl::SurfaceRaycaster::SurfaceRaycaster (grasp_envelope::embree::DevicePtr device) :
  device_ (device ? std::move (device) : grasp_envelope::embree::defaultDevice ()), draw_ (new DrawList)
{
  clear ();
}

pcl::SurfaceRaycaster::~SurfaceRaycaster () = default;

void
pcl::SurfaceRaycaster::resetScene ()
{
  scene_.reset (new RaycastScene (device_));
  // Block meshes are replaced between frames: a dynamic scene rebuilds faster.
  scene_->setDynamic (true);
  scene_->commit ();
}

void
pcl::SurfaceRaycaster::clear ()
{
  entries_.clear ();
  draw_->blocks.clear ();
  num_blocks_ = 0;
  resetScene ();
}

void
pcl::SurfaceRaycaster::setMethod (Method method)
{
  if (method == method_)
    return;
  method_ = method;
  // The next update() prepares every block for the new method.
  resetScene ();
  for (auto& e : entries_)
  {
    e->geometries.clear ();
    e->synced_generation = 0;
  }
  method_changed_ = true;
}

void
pcl::SurfaceRaycaster::setInputVolume (const SparseTSDFVolume::ConstPtr& volume)
{
  clear ();
  addVolume (volume, 0);
}

std::size_t
pcl::SurfaceRaycaster::addVolume (const SparseTSDFVolume::ConstPtr& volume, std::uint32_t user_id)
{
  if (!volume)
    throw pcl::BadArgumentException ("SurfaceRaycaster::addVolume: null volume", __FILE__, __func__,
                                     __LINE__);
  std::unique_ptr<Entry> e (new Entry);
  e->volume = volume;
  e->mesher.setInputVolume (volume);
  e->user_id = user_id;
  entries_.push_back (std::move (e));
  return entries_.size () - 1;
}

const pcl::TSDFMesher&
pcl::SurfaceRaycaster::getMesher (std::size_t index) const
{
  if (index >= entries_.size ())
    throw pcl::BadArgumentException ("SurfaceRaycaster::getMesher: no volume " + std::to_string (index),
                                     __FILE__, __func__, __LINE__);
  return entries_[index]->mesher;
}

std::size_t
pcl::SurfaceRaycaster::numTriangles () const
{
  std::size_t n = 0;
  for (const DrawBlock& b : draw_->blocks)
    n += b.mesh->triangles.size ();
  return n;
}

std::size_t
pcl::SurfaceRaycaster::update ()
{
  const bool embree = method_ == Method::EMBREE;
  std::size_t replaced = 0;
  bool changed = method_changed_;
  for (auto& ep : entries_)
  {
    Entry& e = *ep;
    e.mesher.update ();
    for (const Eigen::Vector3i& b : e.mesher.removedBlocks ())
    {
      auto it = e.geometries.find (grasp_envelope::packCellKey (b));
      if (it != e.geometries.end ())
      {
        if (embree)
          scene_->removeMesh (it->second);
        e.geometries.erase (it);
        ++replaced;
      }
    }
    if (e.mesher.generation () == e.synced_generation)
      continue;
    const std::uint64_t synced = e.synced_generation;
    e.mesher.forEachBlockMesh (
      [&] (const TSDFBlockMesh& m)
      {
        if (m.generation <= synced)
          return;
        const std::uint64_t key = grasp_envelope::packCellKey (m.block_index);
        auto it = e.geometries.find (key);
        if (it != e.geometries.end ())
        {
          if (embree)
            scene_->removeMesh (it->second);
          e.geometries.erase (it);
        }
        if (!m.triangles.empty ())
          e.geometries.emplace (key, embree ? scene_->addMesh (m.vertices, m.triangles, e.user_id) : 0u);
        ++replaced;
      });
    e.synced_generation = e.mesher.generation ();
  }
  if (embree)
    scene_->commit ();
  changed = changed || replaced > 0;
  method_changed_ = false;
  if (!changed)
    return 0;
  // The blocks to draw: pointers into the meshers, valid until their next update().
  draw_->blocks.clear ();
  for (auto& ep : entries_)
    ep->mesher.forEachBlockMesh (
      [&] (const TSDFBlockMesh& m)
      {
        if (m.triangles.empty ())
          return;
        DrawBlock b;
        b.mesh = &m;
        b.user_id = ep->user_id;
        b.lo = b.hi = m.vertices.front ();
        for (const Eigen::Vector3f& v : m.vertices)
        {
          b.lo = b.lo.cwiseMin (v);
          b.hi = b.hi.cwiseMax (v);
        }
        draw_->blocks.push_back (b);
      });
  num_blocks_ = draw_->blocks.size ();
  return replaced;
}

namespace
{

// Draws the blocks into a depth buffer: the first hit along each pixel's ray (direction
// (xs[u], ys[v], 1) in the camera frame, so the ray parameter is the depth) within
// (0, max_depth]. A triangle (a, b, c) in the camera frame holds the ray of direction d when
// the three triple products (a × b)·d, (b × c)·d, (c × a)·d have one sign (zero included):
// the test in ray space, exact in sign for a pixel on a shared edge (the neighbour's edge
// function is the exact negation), valid for triangles reaching behind the camera too.
void
drawZBuffer (const std::vector<DrawBlock>& blocks, int threads, const pcl::CameraIntrinsics& k,
             const Eigen::Isometry3f& camera_to_map, float max_depth, std::vector<float>& depth,
             std::vector<float>* normals, std::vector<std::uint32_t>* labels)
{
  // The calling thread's scratch; the parallel regions below share it through this reference.
  static thread_local ZBufferScratch scratch;
  ZBufferScratch& s = scratch;
  const int w = k.width, h = k.height;
  const std::size_t n = static_cast<std::size_t> (w) * h;
  const float inf = std::numeric_limits<float>::infinity ();
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  s.z.assign (n, inf);
  s.block.resize (n);
  s.normal.resize (3 * n);
  s.xs.resize (w);
  s.ys.resize (h);
  for (int u = 0; u < w; ++u)
    s.xs[u] = (u - k.cx) / k.fx;
  for (int v = 0; v < h; ++v)
    s.ys[v] = (v - k.cy) / k.fy;
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const Eigen::Vector3f o = camera_to_map.translation ();
  const Eigen::Vector3f t_cw = -(r_cw * o);
  float rm[9], tm[3]; // r_cw row-major and t_cw, for the loops below
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
      rm[3 * i + j] = r_cw (i, j);
    tm[i] = t_cw[i];
  }
  const int num_blocks = static_cast<int> (blocks.size ());
  s.rect.resize (4 * static_cast<std::size_t> (num_blocks));
  s.zmin.resize (num_blocks);
  // Pixel rectangles of the blocks' boxes (conservative, a pixel of margin for rounding);
  // blocks wholly behind the camera, beyond max_depth or outside the image are dropped.
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int i = 0; i < num_blocks; ++i)
  {
    const DrawBlock& b = blocks[i];
    float zlo = inf, zhi = -inf, ulo = inf, uhi = -inf, vlo = inf, vhi = -inf;
    for (int c = 0; c < 8; ++c)
    {
      const Eigen::Vector3f p ((c & 1) ? b.hi.x () : b.lo.x (), (c & 2) ? b.hi.y () : b.lo.y (),
                               (c & 4) ? b.hi.z () : b.lo.z ());
      const Eigen::Vector3f q = r_cw * p + t_cw;
      zlo = std::min (zlo, q.z ());
      zhi = std::max (zhi, q.z ());
      if (q.z () > 0.f)
      {
        const float u = k.fx * q.x () / q.z () + k.cx, v = k.fy * q.y () / q.z () + k.cy;
        ulo = std::min (ulo, u);
        uhi = std::max (uhi, u);
        vlo = std::min (vlo, v);
        vhi = std::max (vhi, v);
      }
    }
    int* rc = &s.rect[4 * static_cast<std::size_t> (i)];
    s.zmin[i] = zlo;
    if (zhi <= 0.f || zlo > max_depth)
    {
      rc[0] = 1;
      rc[1] = 0; // empty
      continue;
    }
    if (zlo <= 1e-6f)
    {
      // Reaches (nearly) behind the camera: its projection is unbounded.
      rc[0] = 0;
      rc[1] = w - 1;
      rc[2] = 0;
      rc[3] = h - 1;
      continue;
    }
    rc[0] = static_cast<int> (std::max (0.f, std::ceil (std::max (ulo - 1.f, -1.f))));
    rc[1] = static_cast<int> (
      std::min (static_cast<float> (w - 1), std::floor (std::min (uhi + 1.f, float (w)))));
    rc[2] = static_cast<int> (std::max (0.f, std::ceil (std::max (vlo - 1.f, -1.f))));
    rc[3] = static_cast<int> (
      std::min (static_cast<float> (h - 1), std::floor (std::min (vhi + 1.f, float (h)))));
  }
  s.order.clear ();
  for (int i = 0; i < num_blocks; ++i)
  {
    const int* rc = &s.rect[4 * static_cast<std::size_t> (i)];
    if (rc[0] <= rc[1] && rc[2] <= rc[3])
      s.order.push_back (static_cast<std::uint32_t> (i));
  }
  // Nearest first, so that blocks behind what is drawn can be skipped (ties: block order).
  std::sort (s.order.begin (), s.order.end (),
             [&] (std::uint32_t a, std::uint32_t b)
             { return s.zmin[a] < s.zmin[b] || (s.zmin[a] == s.zmin[b] && a < b); });

  // Bands of rows, one thread each at a time. A pixel's result depends only on the order in
  // which its candidate triangles come (blocks nearest first, triangles in mesh order), so it
  // is the same for any number of threads and bands.
  const int num_bands = threads == 1 ? 1 : std::min (h, 4 * threads);
  const int band_rows = (h + num_bands - 1) / num_bands;
  const std::size_t num_visible = s.order.size ();
  float* zbuf = s.z.data ();
  std::uint32_t* wblock = s.block.data ();
  float* wnormal = s.normal.data ();
  const float* xs = s.xs.data ();
  const float* ys = s.ys.data ();
#pragma omp parallel num_threads(threads)
  {
    std::vector<float> cam;    // camera-frame vertices of a block (x, y, z)
    std::vector<float> pu, pv; // their pixel coordinates (when in front)
#pragma omp for schedule(dynamic, 1)
    for (int band = 0; band < num_bands; ++band)
    {
      const int bv0 = band * band_rows, bv1 = std::min (h, bv0 + band_rows) - 1;
      if (bv0 > bv1)
        continue;
      for (std::size_t oi = 0; oi < num_visible; ++oi)
      {
        const std::uint32_t bi = s.order[oi];
        const int* rc = &s.rect[4 * static_cast<std::size_t> (bi)];
        const int rv0 = std::max (rc[2], bv0), rv1 = std::min (rc[3], bv1);
        if (rv0 > rv1)
          continue;
        // Skip a block behind everything drawn in its rectangle: none of its depths can be
        // nearer (a triangle needs a strictly nearer depth to replace one drawn).
        const float bz = s.zmin[bi];
        bool occluded = true;
        for (int v = rv0; v <= rv1 && occluded; ++v)
        {
          const float* zr = zbuf + static_cast<std::size_t> (v) * w;
          for (int u = rc[0]; u <= rc[1]; ++u)
            if (zr[u] > bz)
            {
              occluded = false;
              break;
            }
        }
        if (occluded)
          continue;
        const pcl::TSDFBlockMesh& m = *blocks[bi].mesh;
        const std::size_t nv = m.vertices.size ();
        cam.resize (3 * nv);
        pu.resize (nv);
        pv.resize (nv);
        for (std::size_t j = 0; j < nv; ++j)
        {
          const float* p = m.vertices[j].data ();
          const float qx = rm[0] * p[0] + rm[1] * p[1] + rm[2] * p[2] + tm[0];
          const float qy = rm[3] * p[0] + rm[4] * p[1] + rm[5] * p[2] + tm[1];
          const float qz = rm[6] * p[0] + rm[7] * p[1] + rm[8] * p[2] + tm[2];
          cam[3 * j] = qx;
          cam[3 * j + 1] = qy;
          cam[3 * j + 2] = qz;
          if (qz > 1e-6f)
          {
            const float iz = 1.f / qz;
            pu[j] = k.fx * qx * iz + k.cx;
            pv[j] = k.fy * qy * iz + k.cy;
          }
          else
            pu[j] = pv[j] = nan;
        }
        const std::size_t nt = m.triangles.size ();
        const int* tris = m.triangles.front ().data ();
        for (std::size_t ti = 0; ti < nt; ++ti)
        {
          const int i0 = tris[3 * ti], i1 = tris[3 * ti + 1], i2 = tris[3 * ti + 2];
          int u0, u1, v0, v1;
          const float ua = pu[i0], ub = pu[i1], uc = pu[i2];
          if (std::isnan (ua) || std::isnan (ub) || std::isnan (uc))
          {
            // Reaching behind the camera: every pixel of the rectangle is a candidate.
            if (std::max (cam[3 * i0 + 2], std::max (cam[3 * i1 + 2], cam[3 * i2 + 2])) <= 0.f)
              continue;
            u0 = rc[0];
            u1 = rc[1];
            v0 = rv0;
            v1 = rv1;
          }
          else
          {
            // Pixel centres in the projected triangle's box, with a margin for rounding
            // (the ray-space test below decides).
            const float va = pv[i0], vb = pv[i1], vc = pv[i2];
            const float fu0 = std::ceil (std::min (ua, std::min (ub, uc)) - 1e-3f);
            const float fu1 = std::floor (std::max (ua, std::max (ub, uc)) + 1e-3f);
            const float fv0 = std::ceil (std::min (va, std::min (vb, vc)) - 1e-3f);
            const float fv1 = std::floor (std::max (va, std::max (vb, vc)) + 1e-3f);
            if (fu0 > fu1 || fv0 > fv1 || fu0 > rc[1] || fu1 < rc[0] || fv0 > rv1 || fv1 < rv0)
              continue;
            u0 = std::max (rc[0], static_cast<int> (fu0));
            u1 = std::min (rc[1], static_cast<int> (fu1));
            v0 = std::max (rv0, static_cast<int> (fv0));
            v1 = std::min (rv1, static_cast<int> (fv1));
          }
          const float ax = cam[3 * i0], ay = cam[3 * i0 + 1], az = cam[3 * i0 + 2];
          const float bx = cam[3 * i1], by = cam[3 * i1 + 1], bz = cam[3 * i1 + 2];
          const float cx = cam[3 * i2], cy = cam[3 * i2 + 1], cz = cam[3 * i2 + 2];
          // Plane n·p = n·a: depth = (n·a) / (n·d).
          const float ux = bx - ax, uy = by - ay, uz = bz - az, wx = cx - ax, wy = cy - ay, wz = cz - az;
          const float nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
          const float na = nx * ax + ny * ay + nz * az;
          if (na == 0.f)
            continue; // degenerate, or its plane passes through the camera
          // Edge functions E(u, v) = e·(xs[u], ys[v], 1), written out so that swapping an
          // edge's ends negates e exactly. A ray ahead (depth > 0) through the triangle has
          // all three of the sign of n·a = det(a, b, c): multiplied by that sign, the test
          // is min(E) ≥ 0.
          const float sg = na > 0.f ? 1.f : -1.f;
          const float e0x = sg * (ay * bz - az * by), e0y = sg * (az * bx - ax * bz),
                      e0z = sg * (ax * by - ay * bx);
          const float e1x = sg * (by * cz - bz * cy), e1y = sg * (bz * cx - bx * cz),
                      e1z = sg * (bx * cy - by * cx);
          const float e2x = sg * (cy * az - cz * ay), e2y = sg * (cz * ax - cx * az),
                      e2z = sg * (cx * ay - cy * ax);
          for (int v = v0; v <= v1; ++v)
          {
            const float y = ys[v];
            const float f0 = e0y * y + e0z, f1 = e1y * y + e1z, f2 = e2y * y + e2z;
            const float g = ny * y + nz;
            const std::size_t row = static_cast<std::size_t> (v) * w;
            for (int u = u0; u <= u1; ++u)
            {
              const float x = xs[u];
              const float e = std::min (e0x * x + f0, std::min (e1x * x + f1, e2x * x + f2));
              const float z = na / (nx * x + g);
              const std::size_t p = row + u;
              if ((e >= 0.f) & (z > 0.f) & (z <= max_depth) & (z < zbuf[p]))
              {
                zbuf[p] = z;
                wblock[p] = bi;
                float* nn = wnormal + 3 * p;
                nn[0] = nx;
                nn[1] = ny;
                nn[2] = nz;
              }
            }
          }
        }
      }
    }
  }
  // Outputs: the depth, the winning triangle's unit normal (map frame, facing the camera),
  // the label.
  depth.resize (n);
  if (normals)
    normals->resize (3 * n);
  if (labels)
    labels->resize (n);
  float rr[9]; // camera_to_map rotation, row-major
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      rr[3 * i + j] = camera_to_map.linear () (i, j);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
    {
      const std::size_t p = static_cast<std::size_t> (v) * w + u;
      const bool hit = zbuf[p] < inf;
      depth[p] = hit ? zbuf[p] : nan;
      if (labels)
        (*labels)[p] = hit ? blocks[wblock[p]].user_id : 0u;
      if (!normals)
        continue;
      float* out = normals->data () + 3 * p;
      if (!hit)
      {
        out[0] = out[1] = out[2] = nan;
        continue;
      }
      // The winning triangle's normal, camera frame → map frame, facing the camera.
      const float* nc = wnormal + 3 * p;
      float mx = rr[0] * nc[0] + rr[1] * nc[1] + rr[2] * nc[2];
      float my = rr[3] * nc[0] + rr[4] * nc[1] + rr[5] * nc[2];
      float mz = rr[6] * nc[0] + rr[7] * nc[1] + rr[8] * nc[2];
      const float len = std::sqrt (mx * mx + my * my + mz * mz);
      const float sgn = (nc[0] * xs[u] + nc[1] * ys[v] + nc[2]) > 0.f ? -1.f / len : 1.f / len;
      const Eigen::Vector3f nm (mx * sgn, my * sgn, mz * sgn);
      out[0] = nm.x ();
      out[1] = nm.y ();
      out[2] = nm.z ();
    }
}

} // namespace

void
pcl::SurfaceRaycaster::renderDepth (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                                    std::vector<float>& depth, std::vector<float>* normals_map,
                                    std::vector<std::uint32_t>* labels, float max_depth) const
{
  if (method_ == Method::EMBREE)
  {
    scene_->castCameraImages (k, camera_to_map, depth, normals_map, labels, max_depth);
    return;
  }
  std::string error;
  if (!k.isValid (&error))
    throw pcl::BadArgumentException ("SurfaceRaycaster: " + error, __FILE__, __func__, __LINE__);
  const int threads
    = num_threads_ > 0 ? static_cast<int> (num_threads_) : std::max (1, omp_get_max_threads ());
  drawZBuffer (draw_->blocks, threads, k, camera_to_map, max_depth, depth, normals_map, labels);
}

void
pcl::SurfaceRaycaster::render (const CameraIntrinsics& k, const Eigen::Isometry3f& camera_to_map,
                               pcl::PointCloud<pcl::PointNormal>& image, std::vector<std::uint32_t>* labels,
                               float max_depth) const
{
  std::vector<float> depth, normals;
  renderDepth (k, camera_to_map, depth, &normals, labels, max_depth);
  image.resize (static_cast<std::size_t> (k.width) * k.height);
  image.width = static_cast<std::uint32_t> (k.width);
  image.height = static_cast<std::uint32_t> (k.height);
  image.is_dense = false;
  const Eigen::Matrix3f r_cw = camera_to_map.linear ().transpose ();
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u)
    {
      const std::size_t i = static_cast<std::size_t> (v) * k.width + u;
      pcl::PointNormal& p = image[i];
      const float z = depth[i];
      if (!std::isfinite (z))
      {
        p.x = p.y = p.z = p.normal_x = p.normal_y = p.normal_z = nan;
        p.curvature = 0.f;
        continue;
      }
      p.getVector3fMap () = Eigen::Vector3f ((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      p.getNormalVector3fMap ()
        = r_cw * Eigen::Vector3f (normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
      p.curvature = 0.f;
    }
}

void
pcl::grasp_envelope::reference::raymarchTSDF (const SparseTSDFVolume& volume, const CameraIntrinsics& k,
                                              const Eigen::Isometry3f& camera_to_map,
                                              pcl::PointCloud<pcl::PointNormal>& image, float min_depth,
                                              float max_depth)
{
  std::string error;
  if (!k.isValid (&error))
    throw pcl::BadArgumentException ("raymarchTSDF: " + error, __FILE__, __func__, __LINE__);
  image.resize (static_cast<std::size_t> (k.width) * k.height);
  image.width = static_cast<std::uint32_t> (k.width);
  image.height = static_cast<std::uint32_t> (k.height);
  image.is_dense = false;
  const float vs = volume.getVoxelSize ();
  const float bs = vs * TSDFBlock::kSide;
  const Eigen::Matrix3f r = camera_to_map.linear ();
  const Eigen::Matrix3f r_cw = r.transpose ();
  const Eigen::Vector3f o = camera_to_map.translation ();
  const float nan = std::numeric_limits<float>::quiet_NaN ();
  const int n = k.width * k.height;
#pragma omp parallel for schedule(dynamic, 64)
  for (int i = 0; i < n; ++i)
  {
    const int u = i % k.width, v = i / k.width;
    pcl::PointNormal& out = image[i];
    out.x = out.y = out.z = out.normal_x = out.normal_y = out.normal_z = nan;
    out.curvature = 0.f;
    const Eigen::Vector3f ray_cam ((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.f);
    const Eigen::Vector3f d = r * ray_cam; // t is the depth along the optical axis
    const float len = d.norm ();
    float t = min_depth, t_prev = 0.f, s_prev = 0.f;
    bool prev_valid = false;
    while (t < max_depth)
    {
      const Eigen::Vector3f p = o + t * d;
      const Eigen::Vector3i b ((p / bs).array ().floor ().cast<int> ());
      if (!volume.findBlock (b))
      {
        // Skip to where the ray leaves this block.
        float t_exit = std::numeric_limits<float>::infinity ();
        for (int a = 0; a < 3; ++a)
          if (d[a] != 0.f)
          {
            const float bound = (d[a] > 0.f ? (b[a] + 1) : b[a]) * bs;
            t_exit = std::min (t_exit, (bound - o[a]) / d[a]);
          }
        t = std::max (t_exit, t) + 1e-4f / len;
        prev_valid = false;
        continue;
      }
      float s;
      if (!volume.getDistance (p, s))
      {
        prev_valid = false;
        t += 0.5f * vs / len;
        continue;
      }
      if (prev_valid && s_prev > 0.f && s <= 0.f)
      {
        // Zero crossing in [t_prev, t]: bisection on the trilinear distance.
        float lo = t_prev, hi = t, s_lo = s_prev, s_hi = s;
        for (int it = 0; it < 12; ++it)
        {
          const float mid = 0.5f * (lo + hi);
          float sm;
          if (!volume.getDistance (o + mid * d, sm))
            break;
          if (sm > 0.f)
          {
            lo = mid;
            s_lo = sm;
          }
          else
          {
            hi = mid;
            s_hi = sm;
          }
        }
        const float t_hit = (s_lo - s_hi) != 0.f ? lo + (hi - lo) * s_lo / (s_lo - s_hi) : 0.5f * (lo + hi);
        const Eigen::Vector3f hit = o + t_hit * d;
        float sh;
        Eigen::Vector3f g;
        out.getVector3fMap () = ray_cam * t_hit;
        if (volume.getDistanceAndGradient (hit, sh, g) && g.squaredNorm () > 0.f)
        {
          Eigen::Vector3f nc = r_cw * g.normalized ();
          out.getNormalVector3fMap () = nc;
        }
        break;
      }
      prev_valid = true;
      t_prev = t;
      s_prev = s;
      // At most two voxels a step, so a wall two voxels thick is never stepped over.
      t += std::min (2.f * vs, std::max (0.5f * vs, 0.8f * std::abs (s))) / len;
    }
  }
}
