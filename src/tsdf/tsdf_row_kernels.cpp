// AVX2 row kernels of the projective update and of free-space tracking (tsdf_row_kernels.h).
// Compiled for baseline x86-64; only these functions carry the avx2 target and run when the CPU
// reports it.
#include "tsdf_row_kernels.h"

#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define PCL_GE_TSDF_HAVE_AVX2_KERNELS 1
#endif

namespace
{

using pcl::grasp_envelope::detail::RowKernels;
using pcl::grasp_envelope::detail::RowUpdateSettings;

#ifdef PCL_GE_TSDF_HAVE_AVX2_KERNELS

// Projects the 8 voxel centres of a row; lanes that miss the image or have no depth there are
// cleared from the returned mask. z and d receive the centres' depths and the measured depths.
__attribute__ ((target ("avx2"))) inline __m256
projectRow (const RowUpdateSettings& s, const float row[3], const float ax[3], __m256 z_min, __m256& z,
            __m256& d)
{
  const __m256 lane = _mm256_setr_ps (0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f);
  const __m256 x = _mm256_add_ps (_mm256_set1_ps (row[0]), _mm256_mul_ps (lane, _mm256_set1_ps (ax[0])));
  const __m256 y = _mm256_add_ps (_mm256_set1_ps (row[1]), _mm256_mul_ps (lane, _mm256_set1_ps (ax[1])));
  z = _mm256_add_ps (_mm256_set1_ps (row[2]), _mm256_mul_ps (lane, _mm256_set1_ps (ax[2])));
  __m256 valid = _mm256_cmp_ps (z, z_min, _CMP_GT_OQ);
  if (_mm256_movemask_ps (valid) == 0)
    return valid;
  const __m256 inv_z = _mm256_div_ps (_mm256_set1_ps (1.f), z);
  const __m256 half = _mm256_set1_ps (0.5f);
  // ((f·x)·(1/z) + c) + ½, as the scalar loops evaluate it.
  const __m256 uf = _mm256_add_ps (
    _mm256_add_ps (_mm256_mul_ps (_mm256_mul_ps (_mm256_set1_ps (s.fx), x), inv_z), _mm256_set1_ps (s.cx)),
    half);
  const __m256 vf = _mm256_add_ps (
    _mm256_add_ps (_mm256_mul_ps (_mm256_mul_ps (_mm256_set1_ps (s.fy), y), inv_z), _mm256_set1_ps (s.cy)),
    half);
  const __m256 zero = _mm256_setzero_ps ();
  valid = _mm256_and_ps (valid, _mm256_cmp_ps (uf, zero, _CMP_GE_OQ));
  valid = _mm256_and_ps (valid, _mm256_cmp_ps (vf, zero, _CMP_GE_OQ));
  valid
    = _mm256_and_ps (valid, _mm256_cmp_ps (uf, _mm256_set1_ps (static_cast<float> (s.width)), _CMP_LT_OQ));
  valid
    = _mm256_and_ps (valid, _mm256_cmp_ps (vf, _mm256_set1_ps (static_cast<float> (s.height)), _CMP_LT_OQ));
  if (_mm256_movemask_ps (valid) == 0)
    return valid;
  const __m256i pix = _mm256_add_epi32 (
    _mm256_mullo_epi32 (_mm256_cvttps_epi32 (vf), _mm256_set1_epi32 (s.width)), _mm256_cvttps_epi32 (uf));
  d = _mm256_mask_i32gather_ps (zero, s.depth, pix, valid, 4);
  return valid;
}

__attribute__ ((target ("avx2"))) bool
updateRowAVX2 (const RowUpdateSettings& s, const float row[3], const float ax[3], std::int16_t* sdf_codes,
               std::uint8_t* weight, pcl::TSDFBlock::VoxelMask& free, int row_index)
{
  __m256 z, d;
  const __m256 zero = _mm256_setzero_ps ();
  __m256 valid = projectRow (s, row, ax, zero, z, d);
  if (_mm256_movemask_ps (valid) == 0)
    return false;
  valid = _mm256_and_ps (valid, _mm256_cmp_ps (d, zero, _CMP_GT_OQ)); // false for NaN
  const int valid_bits = _mm256_movemask_ps (valid);
  if (valid_bits == 0)
    return false;
  bool changed = false;
  const __m256 sdf_raw = _mm256_sub_ps (d, z);
  // Free bits of the row: voxel ix + 8·row_index, i.e. byte row_index % 8 of word row_index / 8.
  {
    const unsigned seen = static_cast<unsigned> (_mm256_movemask_ps (_mm256_and_ps (
                            valid, _mm256_cmp_ps (sdf_raw, _mm256_set1_ps (s.voxel_size), _CMP_GT_OQ))))
                          & 0xffu;
    std::uint64_t& word = free[row_index >> 3];
    const int shift = (row_index & 7) * 8;
    const std::uint64_t fresh = static_cast<std::uint64_t> (seen) & ~(word >> shift) & 0xffu;
    if (fresh)
    {
      word |= fresh << shift;
      changed = true;
    }
  }
  const __m256 trunc = _mm256_set1_ps (s.trunc);
  __m256 upd = _mm256_andnot_ps (_mm256_cmp_ps (sdf_raw, _mm256_sub_ps (zero, trunc), _CMP_LT_OQ), valid);
  if (_mm256_movemask_ps (upd) == 0)
    return changed;
  const __m256 sdf = _mm256_min_ps (sdf_raw, trunc);
  const __m256 one = _mm256_set1_ps (1.f);
  __m256 w = s.depth_weighting ? _mm256_min_ps (_mm256_div_ps (one, _mm256_mul_ps (d, d)), one) : one;
  if (s.dropoff)
  {
    const __m256 behind = _mm256_cmp_ps (sdf, _mm256_set1_ps (-s.voxel_size), _CMP_LT_OQ);
    if (_mm256_movemask_ps (_mm256_and_ps (behind, upd)))
    {
      const __m256 fall = _mm256_div_ps (_mm256_add_ps (_mm256_set1_ps (s.dropoff_end), sdf),
                                         _mm256_set1_ps (s.dropoff_end - s.voxel_size));
      const __m256 factor
        = s.dropoff_end < s.trunc ? _mm256_max_ps (fall, _mm256_set1_ps (s.behind_weight)) : fall;
      const __m256 w_behind = _mm256_mul_ps (w, factor);
      w = _mm256_blendv_ps (w, w_behind, behind);
      // Behind the surface a weight that fell to 0 updates nothing.
      upd = _mm256_andnot_ps (_mm256_andnot_ps (_mm256_cmp_ps (w_behind, zero, _CMP_GT_OQ), behind), upd);
      if (_mm256_movemask_ps (upd) == 0)
        return changed;
    }
  }
  // Decode the 8 voxels: distance code · unit, weight code c / 64 below 64, else c − 63.
  const __m128i old_q = _mm_loadu_si128 (reinterpret_cast<const __m128i*> (sdf_codes));
  const __m128i old_c = _mm_loadl_epi64 (reinterpret_cast<const __m128i*> (weight));
  const __m256 old_s
    = _mm256_mul_ps (_mm256_cvtepi32_ps (_mm256_cvtepi16_epi32 (old_q)), _mm256_set1_ps (s.sdf_unit));
  const __m256 old_cf = _mm256_cvtepi32_ps (_mm256_cvtepu8_epi32 (old_c));
  const __m256 c64 = _mm256_set1_ps (64.f);
  const __m256 old_w = _mm256_blendv_ps (_mm256_sub_ps (old_cf, _mm256_set1_ps (63.f)),
                                         _mm256_mul_ps (old_cf, _mm256_set1_ps (1.f / 64.f)),
                                         _mm256_cmp_ps (old_cf, c64, _CMP_LT_OQ));
  const __m256 w_sum = _mm256_add_ps (old_w, w);
  const __m256 new_s
    = _mm256_div_ps (_mm256_add_ps (_mm256_mul_ps (old_s, old_w), _mm256_mul_ps (sdf, w)), w_sum);
  const __m256 new_w = _mm256_min_ps (w_sum, _mm256_set1_ps (s.max_weight));
  // Encode as TSDFBlock::encodeDistance() / encodeWeight(): floor (x + ½), clamped.
  const __m256 half = _mm256_set1_ps (0.5f);
  __m256i q = _mm256_cvttps_epi32 (
    _mm256_floor_ps (_mm256_add_ps (_mm256_mul_ps (new_s, _mm256_set1_ps (s.inv_sdf_unit)), half)));
  q = _mm256_min_epi32 (_mm256_max_epi32 (q, _mm256_set1_epi32 (-pcl::TSDFBlock::kDistanceCodeMax)),
                        _mm256_set1_epi32 (pcl::TSDFBlock::kDistanceCodeMax));
  const __m256i c_frac
    = _mm256_cvttps_epi32 (_mm256_floor_ps (_mm256_add_ps (_mm256_mul_ps (new_w, c64), half)));
  const __m256i c_int = _mm256_add_epi32 (_mm256_cvttps_epi32 (_mm256_floor_ps (_mm256_add_ps (new_w, half))),
                                          _mm256_set1_epi32 (63));
  __m256i c
    = _mm256_castps_si256 (_mm256_blendv_ps (_mm256_castsi256_ps (c_int), _mm256_castsi256_ps (c_frac),
                                             _mm256_cmp_ps (new_w, _mm256_set1_ps (1.f), _CMP_LT_OQ)));
  c = _mm256_min_epi32 (_mm256_max_epi32 (c, _mm256_set1_epi32 (1)), _mm256_set1_epi32 (255));
  // Narrow to 16 / 8 bits (values are in range) and keep the old codes where nothing updates.
  const __m256i upd_i = _mm256_castps_si256 (upd);
  const __m128i mask16
    = _mm_packs_epi32 (_mm256_castsi256_si128 (upd_i), _mm256_extracti128_si256 (upd_i, 1));
  const __m128i q16 = _mm_packs_epi32 (_mm256_castsi256_si128 (q), _mm256_extracti128_si256 (q, 1));
  _mm_storeu_si128 (reinterpret_cast<__m128i*> (sdf_codes), _mm_blendv_epi8 (old_q, q16, mask16));
  const __m128i c16 = _mm_packus_epi32 (_mm256_castsi256_si128 (c), _mm256_extracti128_si256 (c, 1));
  const __m128i c8 = _mm_packus_epi16 (c16, c16);
  const __m128i mask8 = _mm_packs_epi16 (mask16, mask16);
  _mm_storel_epi64 (reinterpret_cast<__m128i*> (weight), _mm_blendv_epi8 (old_c, c8, mask8));
  return true;
}

__attribute__ ((target ("avx2"))) std::uint8_t
freeRowAVX2 (const RowUpdateSettings& s, const float row[3], const float ax[3], float min_depth)
{
  __m256 z, d;
  const __m256 valid = projectRow (s, row, ax, _mm256_set1_ps (min_depth), z, d);
  if (_mm256_movemask_ps (valid) == 0)
    return 0;
  // d > z + voxel (false for NaN)
  const __m256 seen = _mm256_cmp_ps (d, _mm256_add_ps (z, _mm256_set1_ps (s.voxel_size)), _CMP_GT_OQ);
  return static_cast<std::uint8_t> (_mm256_movemask_ps (_mm256_and_ps (valid, seen)));
}

#endif

RowKernels
chooseKernels ()
{
  RowKernels k;
#ifdef PCL_GE_TSDF_HAVE_AVX2_KERNELS
  __builtin_cpu_init ();
  if (__builtin_cpu_supports ("avx2"))
  {
    k.update_row = &updateRowAVX2;
    k.free_row = &freeRowAVX2;
  }
#endif
  return k;
}

} // namespace

const pcl::grasp_envelope::detail::RowKernels&
pcl::grasp_envelope::detail::rowKernels ()
{
  static const RowKernels kernels = chooseKernels ();
  static const RowKernels none;
  const char* scalar = std::getenv ("PCL_GE_TSDF_SCALAR");
  return scalar && *scalar && std::strcmp (scalar, "0") != 0 ? none : kernels;
}
