#include "core/nn/gemm.hpp"

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <utility>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <type_traits>
#include <vector>

namespace isc3::nn::detail {

namespace {

constexpr int kMR = 16, kNR = 6;  // AVX2 micro-tile: 2 registers of rows x 6 columns

// c[0..16) x [0..6) (+)= Σ_p A[p] B[p]ᵀ over packed panels; writes only mv rows and nv columns.
__attribute__((target("avx2,fma"))) void kernel_16x6(int kc, const float* A, const float* B, float* c, long ldc,
                                                     int mv, int nv, bool overwrite) {
  __m256 c00 = _mm256_setzero_ps(), c01 = c00, c02 = c00, c03 = c00, c04 = c00, c05 = c00;
  __m256 c10 = c00, c11 = c00, c12 = c00, c13 = c00, c14 = c00, c15 = c00;
  for (int p = 0; p < kc; ++p) {
    const __m256 a0 = _mm256_loadu_ps(A), a1 = _mm256_loadu_ps(A + 8);
    __m256 b = _mm256_broadcast_ss(B + 0);
    c00 = _mm256_fmadd_ps(a0, b, c00);
    c10 = _mm256_fmadd_ps(a1, b, c10);
    b = _mm256_broadcast_ss(B + 1);
    c01 = _mm256_fmadd_ps(a0, b, c01);
    c11 = _mm256_fmadd_ps(a1, b, c11);
    b = _mm256_broadcast_ss(B + 2);
    c02 = _mm256_fmadd_ps(a0, b, c02);
    c12 = _mm256_fmadd_ps(a1, b, c12);
    b = _mm256_broadcast_ss(B + 3);
    c03 = _mm256_fmadd_ps(a0, b, c03);
    c13 = _mm256_fmadd_ps(a1, b, c13);
    b = _mm256_broadcast_ss(B + 4);
    c04 = _mm256_fmadd_ps(a0, b, c04);
    c14 = _mm256_fmadd_ps(a1, b, c14);
    b = _mm256_broadcast_ss(B + 5);
    c05 = _mm256_fmadd_ps(a0, b, c05);
    c15 = _mm256_fmadd_ps(a1, b, c15);
    A += kMR;
    B += kNR;
  }
  const __m256 lo[kNR] = {c00, c01, c02, c03, c04, c05};
  const __m256 hi[kNR] = {c10, c11, c12, c13, c14, c15};
  if (mv == kMR) {
    for (int j = 0; j < nv; ++j) {
      float* cj = c + j * ldc;
      if (overwrite) {
        _mm256_storeu_ps(cj, lo[j]);
        _mm256_storeu_ps(cj + 8, hi[j]);
      } else {
        _mm256_storeu_ps(cj, _mm256_add_ps(_mm256_loadu_ps(cj), lo[j]));
        _mm256_storeu_ps(cj + 8, _mm256_add_ps(_mm256_loadu_ps(cj + 8), hi[j]));
      }
    }
    return;
  }
  alignas(32) float tile[kNR][kMR];
  for (int j = 0; j < kNR; ++j) {
    _mm256_store_ps(tile[j], lo[j]);
    _mm256_store_ps(tile[j] + 8, hi[j]);
  }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < mv; ++i) c[i + j * ldc] = overwrite ? tile[j][i] : c[i + j * ldc] + tile[j][i];
}

// y (+)= A x where A's rows are contiguous (A(i, p) = a[i·lda + p], a transposed weight): dot products,
// four rows at a time. The batch-1 backward product.
__attribute__((target("avx2,fma"))) void gemv_rows(int m, int k, const float* a, long lda, const float* x, float* y,
                                                   bool accumulate) {
  auto hsum = [](__m256 v) __attribute__((target("avx2,fma"))) {
    const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
    return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
  };
  int i = 0;
  for (; i + 4 <= m; i += 4) {
    const float *r0 = a + i * lda, *r1 = r0 + lda, *r2 = r1 + lda, *r3 = r2 + lda;
    __m256 s0 = _mm256_setzero_ps(), s1 = s0, s2 = s0, s3 = s0;
    int p = 0;
    for (; p + 8 <= k; p += 8) {
      const __m256 xv = _mm256_loadu_ps(x + p);
      s0 = _mm256_fmadd_ps(_mm256_loadu_ps(r0 + p), xv, s0);
      s1 = _mm256_fmadd_ps(_mm256_loadu_ps(r1 + p), xv, s1);
      s2 = _mm256_fmadd_ps(_mm256_loadu_ps(r2 + p), xv, s2);
      s3 = _mm256_fmadd_ps(_mm256_loadu_ps(r3 + p), xv, s3);
    }
    float d[4] = {hsum(s0), hsum(s1), hsum(s2), hsum(s3)};
    for (; p < k; ++p) {
      d[0] += r0[p] * x[p];
      d[1] += r1[p] * x[p];
      d[2] += r2[p] * x[p];
      d[3] += r3[p] * x[p];
    }
    for (int r = 0; r < 4; ++r) y[i + r] = accumulate ? y[i + r] + d[r] : d[r];
  }
  for (; i < m; ++i) {
    float d = 0;
    for (int p = 0; p < k; ++p) d += a[i * lda + p] * x[p];
    y[i] = accumulate ? y[i] + d : d;
  }
}

// The AVX-512 tile: 2 registers of 16 rows x 12 columns (24 accumulators of 32).
__attribute__((target("avx512f"))) void kernel_32x12(int kc, const float* A, const float* B, float* c, long ldc,
                                                     int mv, int nv, bool overwrite) {
  __m512 lo[12], hi[12];
#pragma GCC unroll 12
  for (int j = 0; j < 12; ++j) lo[j] = hi[j] = _mm512_setzero_ps();
  for (int p = 0; p < kc; ++p) {
    const __m512 a0 = _mm512_loadu_ps(A), a1 = _mm512_loadu_ps(A + 16);
#pragma GCC unroll 12
    for (int j = 0; j < 12; ++j) {
      const __m512 b = _mm512_set1_ps(B[j]);
      lo[j] = _mm512_fmadd_ps(a0, b, lo[j]);
      hi[j] = _mm512_fmadd_ps(a1, b, hi[j]);
    }
    A += 32;
    B += 12;
  }
  if (mv == 32) {
    for (int j = 0; j < nv; ++j) {
      float* cj = c + j * ldc;
      if (overwrite) {
        _mm512_storeu_ps(cj, lo[j]);
        _mm512_storeu_ps(cj + 16, hi[j]);
      } else {
        _mm512_storeu_ps(cj, _mm512_add_ps(_mm512_loadu_ps(cj), lo[j]));
        _mm512_storeu_ps(cj + 16, _mm512_add_ps(_mm512_loadu_ps(cj + 16), hi[j]));
      }
    }
    return;
  }
  alignas(64) float tile[12][32];
  for (int j = 0; j < 12; ++j) {
    _mm512_store_ps(tile[j], lo[j]);
    _mm512_store_ps(tile[j] + 16, hi[j]);
  }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < mv; ++i) c[i + j * ldc] = overwrite ? tile[j][i] : c[i + j * ldc] + tile[j][i];
}

// y (+)= A x for a column-major A (m x k): the batch-1 product.
__attribute__((target("avx2,fma"))) void gemv_colmajor(int m, int k, const float* a, long lda, const float* x,
                                                       long x_stride, float* y, bool accumulate) {
  int i = 0;
  for (; i + 32 <= m; i += 32) {
    __m256 s0 = _mm256_setzero_ps(), s1 = s0, s2 = s0, s3 = s0;
    for (int p = 0; p < k; ++p) {
      const float* col = a + i + p * lda;
      const __m256 xp = _mm256_broadcast_ss(x + p * x_stride);
      s0 = _mm256_fmadd_ps(_mm256_loadu_ps(col), xp, s0);
      s1 = _mm256_fmadd_ps(_mm256_loadu_ps(col + 8), xp, s1);
      s2 = _mm256_fmadd_ps(_mm256_loadu_ps(col + 16), xp, s2);
      s3 = _mm256_fmadd_ps(_mm256_loadu_ps(col + 24), xp, s3);
    }
    if (accumulate) {
      s0 = _mm256_add_ps(s0, _mm256_loadu_ps(y + i));
      s1 = _mm256_add_ps(s1, _mm256_loadu_ps(y + i + 8));
      s2 = _mm256_add_ps(s2, _mm256_loadu_ps(y + i + 16));
      s3 = _mm256_add_ps(s3, _mm256_loadu_ps(y + i + 24));
    }
    _mm256_storeu_ps(y + i, s0);
    _mm256_storeu_ps(y + i + 8, s1);
    _mm256_storeu_ps(y + i + 16, s2);
    _mm256_storeu_ps(y + i + 24, s3);
  }
  for (; i + 8 <= m; i += 8) {
    __m256 s = _mm256_setzero_ps();
    for (int p = 0; p < k; ++p) s = _mm256_fmadd_ps(_mm256_loadu_ps(a + i + p * lda), _mm256_broadcast_ss(x + p * x_stride), s);
    if (accumulate) s = _mm256_add_ps(s, _mm256_loadu_ps(y + i));
    _mm256_storeu_ps(y + i, s);
  }
  for (; i < m; ++i) {
    float s = 0;
    for (int p = 0; p < k; ++p) s += a[i + p * lda] * x[p * x_stride];
    y[i] = accumulate ? y[i] + s : s;
  }
}

// The same product with AVX-512, for batch-1 inference: up to 16 registers of 16 rows (256 rows) are
// accumulated at once while the columns of A stream by in memory order (one pass over the weights, the
// access pattern the hardware prefetcher follows best); the last register's rows are masked. Each y_i is
// the same chain of fused multiply-adds over p = 0..k−1 as in gemv_colmajor (and the packed kernels),
// so the two give bit-identical results.
template <int NB>
// bias (if not null): y ← (A x) + bias, then max(y, 0) if relu (the layer's own order of operations).
__attribute__((target("avx512f"))) void gemv_block_avx512(int m, int k, const float* a, long lda, const float* x,
                                                          long x_stride, float* y, bool accumulate,
                                                          const float* bias, bool relu) {
  const __mmask16 tail = m - 16 * (NB - 1) >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (m - 16 * (NB - 1))) - 1u);
  __m512 s[NB];
#pragma GCC unroll 16
  for (int b = 0; b < NB; ++b) s[b] = _mm512_setzero_ps();
  for (int p = 0; p < k; ++p) {
    const float* col = a + long(p) * lda;
    const __m512 xp = _mm512_set1_ps(x[long(p) * x_stride]);
#pragma GCC unroll 16
    for (int b = 0; b + 1 < NB; ++b) s[b] = _mm512_fmadd_ps(_mm512_loadu_ps(col + 16 * b), xp, s[b]);
    s[NB - 1] = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, col + 16 * (NB - 1)), xp, s[NB - 1]);
  }
  if (accumulate) {
#pragma GCC unroll 16
    for (int b = 0; b + 1 < NB; ++b) s[b] = _mm512_add_ps(s[b], _mm512_loadu_ps(y + 16 * b));
    s[NB - 1] = _mm512_add_ps(s[NB - 1], _mm512_maskz_loadu_ps(tail, y + 16 * (NB - 1)));
  }
  if (bias) {
#pragma GCC unroll 16
    for (int b = 0; b + 1 < NB; ++b) s[b] = _mm512_add_ps(s[b], _mm512_loadu_ps(bias + 16 * b));
    s[NB - 1] = _mm512_add_ps(s[NB - 1], _mm512_maskz_loadu_ps(tail, bias + 16 * (NB - 1)));
    if (relu) {
      // max(y, +0) is y > 0 ? y : +0 for every y, NaN and −0 included, like the layers' ReLU.
#pragma GCC unroll 16
      for (int b = 0; b < NB; ++b) s[b] = _mm512_maskz_max_ps(__mmask16(0xFFFF), s[b], _mm512_setzero_ps());
    }
  }
#pragma GCC unroll 16
  for (int b = 0; b + 1 < NB; ++b) _mm512_storeu_ps(y + 16 * b, s[b]);
  _mm512_mask_storeu_ps(y + 16 * (NB - 1), tail, s[NB - 1]);
}

using GemvBlock = void (*)(int, int, const float*, long, const float*, long, float*, bool, const float*, bool);
template <int... NB>
constexpr std::array<GemvBlock, sizeof...(NB)> gemv_blocks(std::integer_sequence<int, NB...>) {
  return {gemv_block_avx512<NB + 1>...};
}

// Rows past the last multiple of 8 go through gemv_colmajor's scalar loop, whose rounding (the compiler's
// code for it) the vector rows do not reproduce: so every row keeps the value gemv_colmajor gives it.
void gemv_colmajor_avx512(int m, int k, const float* a, long lda, const float* x, long x_stride, float* y,
                          bool accumulate) {
  static constexpr auto blocks = gemv_blocks(std::make_integer_sequence<int, 16>{});
  const int m8 = m & ~7;
  for (int i = 0; i < m8; i += 256) {
    const int mi = std::min(256, m8 - i);
    blocks[size_t((mi + 15) / 16 - 1)](mi, k, a + i, lda, x, x_stride, y + i, accumulate, nullptr, false);
  }
  if (m8 < m) gemv_colmajor(m - m8, k, a + m8, lda, x, x_stride, y + m8, accumulate);
}

}  // namespace

bool dense_batch1(int m, int k, const float* w, const float* x, const float* bias, float* y, bool relu) {
  static constexpr auto blocks = gemv_blocks(std::make_integer_sequence<int, 16>{});
  if (m % 8 != 0 || !has_avx512f()) return false;
  for (int i = 0; i < m; i += 256) {
    const int mi = std::min(256, m - i);
    blocks[size_t((mi + 15) / 16 - 1)](mi, k, w + i, m, x, 1, y + i, false, bias + i, relu);
  }
  return true;
}

namespace {

// Packed product after Goto & van de Geijn: B blocks (KC x NC) in panels of NR columns, A blocks (MC x KC)
// in panels of MR rows, an MR x NR register tile per kernel call.
template <int MR, int NR, void (*Kernel)(int, const float*, const float*, float*, long, int, int, bool)>
void gemm_packed(int m, int n, int k, const float* a, long a_rs, long a_cs, const float* b, long b_rs, long b_cs,
                 float* c, long ldc, bool accumulate) {
  constexpr int kMC = 8 * MR, kKC = 256, kNC = 85 * NR;  // A block in L2, a B panel (KC x NR) in L1
  thread_local std::vector<float> packed_a, packed_b;  // grown once per thread
  if (packed_a.size() < size_t(kMC) * kKC) packed_a.resize(size_t(kMC) * kKC);
  if (packed_b.size() < size_t(kKC) * kNC) packed_b.resize(size_t(kKC) * kNC);
  for (int jc = 0; jc < n; jc += kNC) {
    const int nc = std::min(kNC, n - jc);
    for (int pc = 0; pc < k; pc += kKC) {
      const int kc = std::min(kKC, k - pc);
      const bool overwrite = pc == 0 && !accumulate;
      float* bp = packed_b.data();
      for (int jr = 0; jr < nc; jr += NR) {
        const int nv = std::min(NR, nc - jr);
        const float* bsrc = b + long(pc) * b_rs + long(jc + jr) * b_cs;
        for (int p = 0; p < kc; ++p) {
          for (int j = 0; j < nv; ++j) bp[j] = bsrc[long(p) * b_rs + long(j) * b_cs];
          for (int j = nv; j < NR; ++j) bp[j] = 0.0f;
          bp += NR;
        }
      }
      for (int ic = 0; ic < m; ic += kMC) {
        const int mc = std::min(kMC, m - ic);
        float* ap = packed_a.data();
        for (int ir = 0; ir < mc; ir += MR) {
          const int mv = std::min(MR, mc - ir);
          const float* asrc = a + long(ic + ir) * a_rs + long(pc) * a_cs;
          if (a_rs == 1 && mv == MR) {
            for (int p = 0; p < kc; ++p) {
              std::copy(asrc + long(p) * a_cs, asrc + long(p) * a_cs + MR, ap);
              ap += MR;
            }
          } else {
            for (int p = 0; p < kc; ++p) {
              for (int i = 0; i < mv; ++i) ap[i] = asrc[long(i) * a_rs + long(p) * a_cs];
              for (int i = mv; i < MR; ++i) ap[i] = 0.0f;
              ap += MR;
            }
          }
        }
        for (int jr = 0; jr < nc; jr += NR) {
          const int nv = std::min(NR, nc - jr);
          const float* bpanel = packed_b.data() + long(jr / NR) * kc * NR;
          for (int ir = 0; ir < mc; ir += MR) {
            const int mv = std::min(MR, mc - ir);
            Kernel(kc, packed_a.data() + long(ir / MR) * kc * MR, bpanel, c + (ic + ir) + long(jc + jr) * ldc, ldc,
                   mv, nv, overwrite);
          }
        }
      }
    }
  }
}

}  // namespace

namespace {
std::atomic<bool>& simd_enabled() {
  static std::atomic<bool> enabled{[] {
    const char* e = std::getenv("ISC3_NN_SIMD");
    return !(e && std::strcmp(e, "0") == 0);
  }()};
  return enabled;
}
}  // namespace

void set_simd_kernels_enabled(bool enabled) { simd_enabled().store(enabled); }

bool has_avx2_fma() {
  static const bool cpu = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return cpu && simd_enabled().load(std::memory_order_relaxed);
}

namespace {
std::atomic<bool>& avx512_enabled() {
  static std::atomic<bool> enabled{[] {
    const char* e = std::getenv("ISC3_NN_AVX512");
    return !(e && std::strcmp(e, "0") == 0);
  }()};
  return enabled;
}
}  // namespace

void set_avx512_kernels_enabled(bool enabled) { avx512_enabled().store(enabled); }

bool has_avx512f() {
  static const bool cpu = __builtin_cpu_supports("avx512f");
  return cpu && simd_enabled().load(std::memory_order_relaxed) && avx512_enabled().load(std::memory_order_relaxed);
}

void gemm_f32_avx2(int m, int n, int k, const float* a, long a_rs, long a_cs, const float* b, long b_rs, long b_cs,
                   float* c, long ldc, bool accumulate) {
  if (m <= 0 || n <= 0) return;
  if (k <= 0) {
    if (!accumulate)
      for (int j = 0; j < n; ++j) std::fill(c + j * ldc, c + j * ldc + m, 0.0f);
    return;
  }
  if (n == 1 && a_rs == 1) {
    if (has_avx512f())
      gemv_colmajor_avx512(m, k, a, a_cs, b, b_rs, c, accumulate);
    else
      gemv_colmajor(m, k, a, a_cs, b, b_rs, c, accumulate);
    return;
  }
  if (n == 1 && a_cs == 1 && b_rs == 1) {
    gemv_rows(m, k, a, a_rs, b, c, accumulate);
    return;
  }
  if (has_avx512f())
    gemm_packed<32, 12, kernel_32x12>(m, n, k, a, a_rs, a_cs, b, b_rs, b_cs, c, ldc, accumulate);
  else
    gemm_packed<16, 6, kernel_16x6>(m, n, k, a, a_rs, a_cs, b, b_rs, b_cs, c, ldc, accumulate);
}

template <typename S>
void gemm(bool accumulate, const Eigen::Ref<const MatX<S>, 0, Eigen::OuterStride<>>& a, bool trans_a,
          const Eigen::Ref<const MatX<S>, 0, Eigen::OuterStride<>>& b, bool trans_b,
          Eigen::Ref<MatX<S>, 0, Eigen::OuterStride<>> c) {
  if constexpr (std::is_same_v<S, float>) {
    if (has_avx2_fma()) {
      const int m = int(c.rows()), n = int(c.cols()), k = int(trans_a ? a.rows() : a.cols());
      const long a_rs = trans_a ? long(a.outerStride()) : 1, a_cs = trans_a ? 1 : long(a.outerStride());
      const long b_rs = trans_b ? long(b.outerStride()) : 1, b_cs = trans_b ? 1 : long(b.outerStride());
      gemm_f32_avx2(m, n, k, a.data(), a_rs, a_cs, b.data(), b_rs, b_cs, c.data(), long(c.outerStride()), accumulate);
      return;
    }
  }
  if (!accumulate) c.setZero();
  if (trans_a && trans_b)
    c.noalias() += a.transpose() * b.transpose();
  else if (trans_a)
    c.noalias() += a.transpose() * b;
  else if (trans_b)
    c.noalias() += a * b.transpose();
  else
    c.noalias() += a * b;
}

template <typename S>
void add_row_sums(const Eigen::Ref<const MatX<S>, 0, Eigen::OuterStride<>>& a, Eigen::Ref<MatX<S>, 0, Eigen::OuterStride<>> out) {
  thread_local VecX<S> ones;  // grows to the largest batch seen, then never allocates again
  if (ones.size() < a.cols()) ones.setOnes(a.cols());
  if constexpr (std::is_same_v<S, float>) {
    if (has_avx2_fma()) {
      gemv_colmajor(int(a.rows()), int(a.cols()), a.data(), long(a.outerStride()), ones.data(), 1, out.data(), true);
      return;
    }
  }
  out.col(0).noalias() += a * ones.head(a.cols());
}

template void add_row_sums<float>(const Eigen::Ref<const MatX<float>>&, Eigen::Ref<MatX<float>>);
template void add_row_sums<double>(const Eigen::Ref<const MatX<double>>&, Eigen::Ref<MatX<double>>);
template void gemm<float>(bool, const Eigen::Ref<const MatX<float>>&, bool, const Eigen::Ref<const MatX<float>>&, bool,
                          Eigen::Ref<MatX<float>>);
template void gemm<double>(bool, const Eigen::Ref<const MatX<double>>&, bool, const Eigen::Ref<const MatX<double>>&,
                           bool, Eigen::Ref<MatX<double>>);

}  // namespace isc3::nn::detail
