#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/common/occupancy_source.h>
#include <pcl_grasp_envelope/tsdf/projective_frame.h>

#include <pcl/point_cloud.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief One TSDF voxel as the queries return it (decoded from a TSDFBlock's codes):
 * truncated signed distance (metres, positive in front of the surface, clamped to
 * ±truncation) and its accumulated weight (0: never observed). */
struct TSDFVoxel
{
  float sdf = 0.f;    ///< truncated signed distance, metres
  float weight = 0.f; ///< accumulated weight; 0: never observed
};

/** \brief An 8 × 8 × 8 block of voxels, the unit of allocation of a SparseTSDFVolume.
 *
 * Voxel (i, j, k) of block b has the global voxel index g = 8·b + (i, j, k) and its centre
 * at (g + ½)·voxel_size in the map frame; it is stored at v = i + 8·(j + 8·k).
 *
 * Storage, 3 bytes per voxel (voxel() decodes them):
 * - distance: a 16-bit fixed-point fraction of the truncation distance, sdf[v]·#sdf_unit
 *   metres with #sdf_unit = truncation / kDistanceCodeMax (encodeDistance() rounds to the
 *   nearest code), so ±truncation spans ±kDistanceCodeMax;
 * - weight: an 8-bit code (decodeWeight()): codes 0–63 are multiples of 1/64 below 1 (fractional
 *   weights of the behind-surface drop-off and of depth weighting), codes 64–255 the integers
 *   1–192 (kMaxWeight), so the integer weights of ordinary updates are exact.
 */
struct TSDFBlock
{
  static constexpr int kSide = 8;                       ///< voxels along each edge
  static constexpr int kVoxels = kSide * kSide * kSide; ///< voxels in a block
  /** \brief Distance code of +truncation (−kDistanceCodeMax: −truncation). */
  static constexpr int kDistanceCodeMax = 32767;
  /** \brief Largest weight a code holds (code 255); SparseTSDFVolumeParameters::max_weight
   * may not exceed it. */
  static constexpr float kMaxWeight = 192.f;
  /** \brief One bit per voxel of a block (512 bits). */
  using VoxelMask = std::array<std::uint64_t, kVoxels / 64>;

  Eigen::Vector3i index = Eigen::Vector3i::Zero (); ///< block index in the map grid
  /** \brief Metres per distance code: the volume's truncation / kDistanceCodeMax. */
  float sdf_unit = 0.f;
  /** \brief Value of SparseTSDFVolume::modificationCount() when the block last changed. */
  std::uint64_t stamp = 0;
  std::array<std::int16_t, kVoxels> sdf;    ///< distance code of voxel v (see voxel())
  std::array<std::uint8_t, kVoxels> weight; ///< weight code of voxel v (decodeWeight()); 0: unobserved
  /** \brief RGB per voxel (3 bytes each, at 3·v), allocated when the block first fuses a
   * coloured frame (volumes that keep color); empty before. */
  std::vector<std::uint8_t> rgb;
  /** \brief One bit per voxel (bit v % 64 of word v / 64, v = linear(i, j, k)): the voxel's
   * cube holds a measured depth point of some integrated frame. Such a voxel is occupied
   * whatever its signed distance (evidence cells, docs/architecture.md "Unknown space"). */
  VoxelMask evidence{};
  /** \brief One bit per voxel, same layout: some frame's ray passed through the voxel
   * centre more than one voxel in front of its measured depth (per-voxel free space). */
  VoxelMask free{};

  /** \brief Index of voxel (i, j, k) of the block (each in [0, kSide)). */
  static int linear (int i, int j, int k) { return i + kSide * (j + kSide * k); }
  /** \brief Bit \a v (a linear() index) of \a mask. */
  static bool test (const VoxelMask& mask, int v) { return (mask[v >> 6] >> (v & 63)) & 1u; }
  /** \brief Sets bit \a v (a linear() index) of \a mask. */
  static void set (VoxelMask& mask, int v) { mask[v >> 6] |= std::uint64_t (1) << (v & 63); }

  /** \brief Voxel \a v (a linear() index), decoded: distance in metres and weight. */
  TSDFVoxel voxel (int v) const { return {static_cast<float> (sdf[v]) * sdf_unit, decodeWeight (weight[v])}; }
  /** \brief True when voxel \a v has been observed (positive weight). */
  bool observed (int v) const { return weight[v] != 0; }

  /** \brief Weight of code \a c: c / 64 for c < 64, else c − 63 (1 to 192). */
  static float decodeWeight (std::uint8_t c)
  {
    return c < 64 ? static_cast<float> (c) * (1.f / 64.f) : static_cast<float> (c) - 63.f;
  }
  /** \brief Code of the positive weight \a w (at most kMaxWeight): below 1 the nearest
   * multiple of 1/64, but at least 1/64 (an observed voxel stays observed); from 1 the nearest
   * integer (halves round up). */
  static std::uint8_t encodeWeight (float w)
  {
    const int c = w < 1.f ? static_cast<int> (std::floor (w * 64.f + 0.5f))
                          : static_cast<int> (std::floor (w + 0.5f)) + 63;
    return static_cast<std::uint8_t> (c < 1 ? 1 : (c > 255 ? 255 : c));
  }
  /** \brief Code of distance \a d (metres) given 1 / sdf_unit: the nearest code (halves
   * round up), clamped to ±kDistanceCodeMax. */
  static std::int16_t encodeDistance (float d, float inv_unit)
  {
    const int q = static_cast<int> (std::floor (d * inv_unit + 0.5f));
    return static_cast<std::int16_t> (q < -kDistanceCodeMax ? -kDistanceCodeMax
                                                            : (q > kDistanceCodeMax ? kDistanceCodeMax : q));
  }
};

/** \brief A dense copy of a region of a SparseTSDFVolume (SparseTSDFVolume::exportDenseRegion). */
struct TSDFDenseGrid
{
  Eigen::Vector3i origin_voxel = Eigen::Vector3i::Zero (); ///< global index of voxel (0, 0, 0)
  Eigen::Vector3i size = Eigen::Vector3i::Zero ();         ///< voxels along x, y, z
  float voxel_size = 0.f;                                  ///< metres
  std::vector<float> sdf;                                  ///< metres; index x + size.x·(y + size.y·z)
  std::vector<float> weight;                               ///< 0 where never observed (or unallocated)
};

/** \brief Settings fixed at construction. */
struct SparseTSDFVolumeParameters
{
  float voxel_size = 0.01f;          ///< edge of a voxel, metres (> 0)
  float truncation_distance = 0.04f; ///< metres, at least one voxel
  /** \brief Weight cap (running average window), at most TSDFBlock::kMaxWeight; stored
   * weights round to the weight codes (TSDFBlock::encodeWeight()). */
  float max_weight = 128.f;
  bool use_color = false; ///< keep an RGB per voxel (of blocks that fuse colour)
  /** \brief Weight a measurement at depth z by min(1, (1 m / z)²) instead of 1
   * (far depths of structured-light sensors are noisier). */
  bool depth_weighting = false;
  /** \brief Behind the surface (distance below −1 voxel) the weight of a measurement falls
   * linearly to 0 at −min(truncation, 2 voxels) (voxblox's weight drop-off, shortened), and
   * beyond that down to −truncation stays at 1 % (the space stays observed), so views of the
   * far side of a wall two voxels thin hardly move its near side. */
  bool weight_dropoff = true;
  float min_depth = 0.1f; ///< metres; nearer pixels are ignored
  float max_depth = 4.0f; ///< metres; farther pixels are ignored
  /** \brief Also record space seen to be empty in front of the measured surfaces outside
   * the truncation band, one bit per voxel (blocks wholly in front of every ray through
   * their footprint at once, others voxel by voxel), so that occupancy queries answer Free
   * there instead of Unknown. Costs one 512-bit mask per block with free voxels (no TSDF
   * voxels are allocated). Inside the band the projective update marks free voxels
   * whatever this says. */
  bool track_free_space = true;
  /** \brief Maximum bytes the volume may hold (blocks and free-space entries); 0: no
   * limit. An integration that would exceed it fails and leaves the map unchanged. */
  std::size_t memory_budget_bytes = 0;
  /** \brief Threads for integration (OpenMP); 0: OpenMP's default. The result is the same
   * for any count. */
  int num_threads = 0;
};

/** \brief Block-sparse truncated signed distance field of depth frames (KinectFusion-style
 * projective integration), with occupancy queries for the grasp envelope estimation.
 *
 * Memory grows with the observed surface: 8³ voxel blocks live in a hash map and are
 * allocated only inside the truncation band around measured depths. Usage: integrate() a
 * ProjectiveFrame, or (PCL idiom) setInputCloud() (organized, camera frame) or
 * setInputDepthImage(), setSensorPose(), optionally setIntrinsics() (else estimated from the
 * organized cloud), then integrate().
 *
 * Occupancy (OccupancySource): a voxel is *occupied* when it holds a measured depth point of
 * any integrated frame (an *evidence* voxel, TSDFBlock::evidence: kept even where averaging
 * over inconsistent poses or sparse depth moved the fused surface away), or when it is
 * observed (positive weight) with a signed distance of at most half a voxel diagonal
 * (√3/2 · voxel_size: the surface may pass through its cube; observed voxels behind the
 * surface are occupied too). A voxel is *free* only when some frame's ray passed its centre
 * more than one voxel in front of the depth measured along it (TSDFBlock::free; outside the
 * truncation band with Parameters::track_free_space), and *unknown* otherwise — also inside
 * allocated blocks. A query cell is Background when any voxel centre in it is occupied or
 * any evidence voxel overlaps it, Free when every voxel centre in it is free, and Unknown
 * otherwise. Cells smaller than a voxel take the label of the voxel containing their centre
 * (Background also when an evidence voxel overlaps them).
 *
 * Integration is parallel over blocks (OpenMP); each voxel is updated by exactly one
 * thread in a fixed order, so the result does not depend on the thread count.
 * Queries are const and thread-safe; integrate() must not run concurrently with them.
 */
class SparseTSDFVolume : public OccupancySource
{
public:
  using Ptr = std::shared_ptr<SparseTSDFVolume>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const SparseTSDFVolume>; ///< shared pointer to const

  /** \brief Settings fixed at construction (see SparseTSDFVolumeParameters). */
  using Parameters = SparseTSDFVolumeParameters;

  /** \brief Throws pcl::BadArgumentException when voxel_size ≤ 0, the truncation is below
   * one voxel, max_weight ≤ 0 or above TSDFBlock::kMaxWeight, or the depth range is empty. */
  explicit SparseTSDFVolume (const Parameters& parameters = Parameters ());
  ~SparseTSDFVolume () override;
  SparseTSDFVolume (const SparseTSDFVolume&) = delete;
  SparseTSDFVolume& operator= (const SparseTSDFVolume&) = delete;

  /** \brief The settings (replaced only by load()). */
  const Parameters& getParameters () const { return parameters_; }
  /** \brief Edge of a voxel, metres. */
  float getVoxelSize () const { return parameters_.voxel_size; }
  /** \brief Truncation distance of the signed distance, metres. */
  float getTruncationDistance () const { return parameters_.truncation_distance; }
  /** \brief Changes the memory budget (bytes, 0: none); existing contents are kept. */
  void setMemoryBudget (std::size_t bytes) { parameters_.memory_budget_bytes = bytes; }

  // ------------------------------------------------------------------ integration input
  /** \brief Fuses \a frame into the volume: the one input path (the setters below fill a
   * ProjectiveFrame and call it). RGB is fused when the volume keeps color; labels are
   * ignored. Pixels outside [min_depth, max_depth] are ignored.
   * \param[in] frame depth image with intrinsics and camera-to-map pose
   * \return false, with the reason logged and in getLastError() (the volume is unchanged),
   * for a frame that fails ProjectiveFrame::isValid(), a frame with no valid depth in range,
   * or a memory budget that the new blocks would exceed. */
  bool integrate (const ProjectiveFrame& frame);

  /** \brief Marks the voxels holding \a points_map (map frame, metres) as evidence
   * (occupied whatever their distance), allocating their blocks if needed (new voxels stay
   * unobserved). For measured points that reach the volume without their distance, e.g.
   * pixels of an object the semantic map gives no instance.
   * \return false, with the reason logged and in getLastError() (the volume is unchanged),
   * when a point is not finite or out of range, or the new blocks would exceed the memory
   * budget. */
  bool addEvidencePoints (const std::vector<Eigen::Vector3f>& points_map);

  /** \brief Organized cloud in the camera optical frame (z forward, metres); the depth of
   * pixel (u, v) is the z of point (u, v); NaN points are ignored. Color is taken when
   * PointT has rgb and the volume keeps color. The cloud is copied into a depth image.
   *
   * Precompiled for pcl::PointXYZ, pcl::PointXYZRGB, pcl::PointXYZRGBA, pcl::PointXYZRGBL
   * and pcl::PointXYZL. */
  template <typename PointT> void setInputCloud (const std::shared_ptr<const pcl::PointCloud<PointT>>& cloud);

  /** \brief The same for a cloud held by non-const pointer (the point type is deduced:
   * `setInputCloud (cloud)`). */
  template <typename PointT> void setInputCloud (const std::shared_ptr<pcl::PointCloud<PointT>>& cloud)
  {
    setInputCloud (std::shared_ptr<const pcl::PointCloud<PointT>> (cloud));
  }

  /** \brief 16-bit depth image with \a depth_scale depth units per metre (1000 for
   * millimetres); 0 and 65535 mean no measurement.
   * \param[in] depth width × height depth values, row-major
   * \param[in] width image width, pixels
   * \param[in] height image height, pixels
   * \param[in] depth_scale depth units per metre (> 0)
   * \param[in] rgb 3 bytes per pixel, or null */
  void setInputDepthImage (const std::uint16_t* depth, int width, int height, float depth_scale,
                           const std::uint8_t* rgb = nullptr);

  /** \brief Float depth image in metres (NaN, ≤ 0: no measurement).
   * \param[in] depth width × height depths, row-major, metres
   * \param[in] width image width, pixels
   * \param[in] height image height, pixels
   * \param[in] rgb 3 bytes per pixel, or null */
  void setInputDepthImage (const float* depth, int width, int height, const std::uint8_t* rgb = nullptr);

  /** \brief Pixels of the input that only carve free space (ProjectiveFrame::carve_only):
   * one byte per pixel (row-major, non-zero: carve only), or empty for none. Kept until
   * replaced; integrate() fails when its size does not match the input. */
  void setInputCarveOnlyMask (std::vector<std::uint8_t> mask) { input_carve_only_ = std::move (mask); }

  /** \brief Pinhole intrinsics of the input; without them, integrate() estimates them from
   * the organized input cloud (a depth image needs them). */
  void setIntrinsics (const CameraIntrinsics& intrinsics)
  {
    intrinsics_ = intrinsics;
    has_intrinsics_ = true;
  }
  /** \brief Forgets intrinsics given before (estimate them from the next cloud). */
  void resetIntrinsics () { has_intrinsics_ = false; }

  /** \brief Camera-to-map pose of the input (map frame, metres). */
  void setSensorPose (const Eigen::Isometry3f& camera_to_map) { pose_ = camera_to_map; }

  /** \brief Fuses the input given by the setters (integrate(const ProjectiveFrame&)).
   * \return false, with the reason logged and in getLastError() (the volume is unchanged),
   * for: no input, an unorganized cloud, missing intrinsics, and every failure of
   * integrate(const ProjectiveFrame&). */
  bool integrate ();

  /** \brief Why the last integrate(), load() or save() failed; empty after a success.
   * (Const queries such as getCells() only log their errors: they run concurrently.) */
  const std::string& getLastError () const { return last_error_; }

  /** \brief Removes everything (parameters kept). */
  void clear ();

  // ------------------------------------------------------------------------- queries
  /** \brief Trilinear signed distance (metres) at \a point_map; false when any of the 8
   * surrounding voxels is unobserved. */
  bool getDistance (const Eigen::Vector3f& point_map, float& distance) const;

  /** \brief Trilinear signed distance and its gradient (analytic derivative of the
   * trilinear interpolant); false when any of the 8 voxels is unobserved.
   * \param[in] point_map the point, map frame
   * \param[out] distance signed distance, metres
   * \param[out] gradient its gradient, per metre (map frame) */
  bool getDistanceAndGradient (const Eigen::Vector3f& point_map, float& distance,
                               Eigen::Vector3f& gradient) const;

  /** \brief Voxel of global index \a voxel_index; false when its block is not allocated. */
  bool getVoxel (const Eigen::Vector3i& voxel_index, TSDFVoxel& voxel) const;

  /** \brief Global index of the voxel containing \a point_map. */
  Eigen::Vector3i voxelIndexOf (const Eigen::Vector3f& point_map) const;

  /** \brief Dense copy of the voxels whose centres lie in \a region; false (logged) when
   * the region is empty/not finite or larger than \a max_voxels voxels.
   * \param[in] region map frame, metres
   * \param[out] grid the copy (unallocated voxels: weight 0, distance = truncation)
   * \param[in] max_voxels largest grid accepted */
  bool exportDenseRegion (const Eigen::AlignedBox3f& region, TSDFDenseGrid& grid,
                          std::size_t max_voxels = std::size_t (1) << 28) const;

  /** \brief The block with index \a block_index, or null. */
  const TSDFBlock* findBlock (const Eigen::Vector3i& block_index) const;

  /** \brief Indices of all allocated blocks (order unspecified). */
  std::vector<Eigen::Vector3i> getBlockIndices () const;

  /** \brief Allocated blocks. */
  std::size_t numBlocks () const;
  /** \brief Voxels with positive weight. */
  std::size_t numObservedVoxels () const;
  /** \brief Blocks, not allocated, in which free-space tracking certified some voxel free. */
  std::size_t numFreeBlocks () const;
  /** \brief Voxels whose cube holds a measured depth point of some integrated frame
   * (TSDFBlock::evidence). */
  std::size_t numEvidenceVoxels () const;
  /** \brief Appends the centres (map frame, metres) of the evidence voxels whose centres
   * lie in \a region: every measured point of the integrated frames lies within half a voxel
   * (per axis) of one of them.
   * \param[in] region map frame, metres
   * \param[out] points receives the centres (appended) */
  void getEvidencePoints (const Eigen::AlignedBox3f& region, std::vector<Eigen::Vector3f>& points) const;
  /** \brief True when the voxel of global index \a voxel_index holds a measured depth point. */
  bool hasEvidence (const Eigen::Vector3i& voxel_index) const;
  /** \brief Bytes held by blocks, the hash maps and the free-space set (an estimate of
   * the heap, within a few percent). */
  std::size_t memoryUsage () const;
  /** \brief Bytes one block takes, with its hash-map entry. */
  std::size_t bytesPerBlock () const;
  /** \brief Counts successful integrations (and load()); blocks changed by an integration
   * get this value as their stamp. */
  std::uint64_t modificationCount () const { return modification_count_; }

  // -------------------------------------------------------------- OccupancySource
  bool getCells (const Eigen::AlignedBox3f& region, float resolution, bool include_unknown,
                 std::vector<OccupancyCell>& cells) const override;
  CellLabel labelAt (const Eigen::Vector3f& point_map, float resolution) const override;
  /** \brief \copybrief OccupancySource::getSubCells
   * Cells no larger than a voxel hold nothing finer than the voxel: with \a resolution at most
   * the voxel size every cell is uniform (and listed as such at once). */
  bool getSubCells (const std::vector<OccupancyCell>& coarse, float resolution, int subdivision,
                    bool include_unknown, std::vector<OccupancyCell>& fine,
                    std::vector<std::uint32_t>& begin) const override;
  /** \brief Bounds of the allocated blocks (and free-space blocks). */
  Eigen::AlignedBox3f bounds () const override;

  // ----------------------------------------------------------------- persistence
  /** \brief Writes a versioned binary file with a checksum; the data go to a temporary
   * file beside \a path that is renamed over it, so an interrupted save leaves the old
   * file intact.
   * \param[in] path the file (.tsdf by convention)
   * \return false, with the reason logged and in getLastError(), on I/O failure. */
  bool save (const std::string& path) const;

  /** \brief Replaces the volume by the contents and parameters of a file written by save()
   * (the memory budget and thread count stay this volume's). When the volume had been
   * modified before, every loaded block gets a new stamp, so observers keyed on
   * modificationCount() (TSDFMesher) re-mesh them.
   * \param[in] path the file
   * \return false, with the reason logged and in getLastError() (the volume is unchanged),
   * when the file is missing, truncated, corrupt or of another version. */
  bool load (const std::string& path);

private:
  struct Impl;
  /** \brief reportError() from \a where, kept for getLastError(). */
  bool fail (const char* where, const std::string& message) const;

  Parameters parameters_;
  std::unique_ptr<Impl> impl_;
  // Image channels of the next integrate() (its intrinsics and pose are filled there).
  ProjectiveFrame input_;
  std::vector<std::uint8_t> input_carve_only_; // see setInputCarveOnlyMask()
  // Why the input cannot be integrated (null or unorganized), reported by integrate().
  std::string input_error_;
  bool has_input_ = false;
  bool input_is_cloud_ = false;
  CameraIntrinsics intrinsics_;
  CameraIntrinsics estimated_intrinsics_;
  bool has_intrinsics_ = false;
  bool has_estimated_intrinsics_ = false;
  Eigen::Isometry3f pose_ = Eigen::Isometry3f::Identity ();
  std::uint64_t modification_count_ = 0;
  mutable std::string last_error_; // const save() reports through it too
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_grasp_envelope/tsdf/impl/sparse_tsdf_volume.hpp>
#endif
