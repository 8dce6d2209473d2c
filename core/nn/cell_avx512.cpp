// The element-wise part of a batch-1 LSTM step with AVX-512 (core/nn/gemm.hpp: lstm_cell_avx512).
//
// The results must be the bits that Eigen gives in the rest of the library, which is built for baseline
// x86-64: there Eigen's logistic and tanh (Eigen 3.4, float) are rational approximations evaluated with
// separate multiplies and adds (no FMA), 4 lanes at a time. The code below evaluates the same operations
// in the same order, 16 lanes at a time. Fused multiply-adds would round differently, so this file is
// compiled without floating-point contraction (the pragmas); the one input range where Eigen's logistic
// switches to its exponential (z < −9) is handed to Eigen itself.
#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#include <immintrin.h>

#include <Eigen/Core>

#include "core/nn/gemm.hpp"

namespace isc3::nn::detail {

namespace {

#define ISC3_AVX512 __attribute__((target("avx512f"), always_inline)) inline
ISC3_AVX512 __m512 madd(__m512 a, __m512 b, __m512 c) { return _mm512_add_ps(_mm512_mul_ps(a, b), c); }
// The masked forms: GCC 12 warns about the undefined source operand of the unmasked _mm512_min_ps.
ISC3_AVX512 __m512 vmin(__m512 a, __m512 b) { return _mm512_maskz_min_ps(__mmask16(0xFFFF), a, b); }
ISC3_AVX512 __m512 vmax(__m512 a, __m512 b) { return _mm512_maskz_max_ps(__mmask16(0xFFFF), a, b); }

// Eigen's scalar_logistic_op<float>::packetOp without FMA, for lanes >= −9.
ISC3_AVX512 __m512 logistic_rational(__m512 z) {
  const __m512 x = vmin(z, _mm512_set1_ps(15.6437711715698242f));
  const __m512 x2 = _mm512_mul_ps(x, x);
  __m512 p = madd(x2, _mm512_set1_ps(4.37031012579801e-11f), _mm512_set1_ps(1.15627324459942e-07f));
  p = madd(x2, p, _mm512_set1_ps(6.08574864600143e-05f));
  p = madd(x2, p, _mm512_set1_ps(8.51377133304701e-03f));
  p = madd(x2, p, _mm512_set1_ps(2.48287947061529e-01f));
  p = _mm512_mul_ps(x, p);
  __m512 q = madd(x2, _mm512_set1_ps(6.10247389755681e-13f), _mm512_set1_ps(5.76102136993427e-09f));
  q = madd(x2, q, _mm512_set1_ps(6.29106785017040e-06f));
  q = madd(x2, q, _mm512_set1_ps(1.70198817374094e-03f));
  q = madd(x2, q, _mm512_set1_ps(1.16817656904453e-01f));
  q = madd(x2, q, _mm512_set1_ps(9.93151921023180e-01f));
  return _mm512_add_ps(_mm512_div_ps(p, q), _mm512_set1_ps(0.5f));
}

// Eigen's own logistic (baseline code, not inlined into the AVX-512 functions).
__attribute__((noinline)) void eigen_logistic16(float* p) {
  Eigen::Map<Eigen::Array<float, 16, 1>> v(p);
  v = v.logistic();
}

// Eigen's logistic of 16 values at p: the rational form, or Eigen itself when a lane is below −9.
__attribute__((target("avx512f"))) void logistic16(float* p) {
  const __m512 z = _mm512_loadu_ps(p);
  if (_mm512_cmp_ps_mask(z, _mm512_set1_ps(-9.0f), _CMP_LT_OQ)) {
    eigen_logistic16(p);
    return;
  }
  _mm512_storeu_ps(p, logistic_rational(z));
}

// Eigen's generic_fast_tanh_float without FMA.
ISC3_AVX512 __m512 tanh16(__m512 a) {
  const __m512 x = vmax(vmin(a, _mm512_set1_ps(7.90531110763549805f)),
                                 _mm512_set1_ps(-7.90531110763549805f));
  const __mmask16 tiny = _mm512_cmp_ps_mask(_mm512_abs_ps(a), _mm512_set1_ps(0.0004f), _CMP_LT_OQ);
  const __m512 x2 = _mm512_mul_ps(x, x);
  __m512 p = madd(x2, _mm512_set1_ps(-2.76076847742355e-16f), _mm512_set1_ps(2.00018790482477e-13f));
  p = madd(x2, p, _mm512_set1_ps(-8.60467152213735e-11f));
  p = madd(x2, p, _mm512_set1_ps(5.12229709037114e-08f));
  p = madd(x2, p, _mm512_set1_ps(1.48572235717979e-05f));
  p = madd(x2, p, _mm512_set1_ps(6.37261928875436e-04f));
  p = madd(x2, p, _mm512_set1_ps(4.89352455891786e-03f));
  p = _mm512_mul_ps(x, p);
  __m512 q = madd(x2, _mm512_set1_ps(1.19825839466702e-06f), _mm512_set1_ps(1.18534705686654e-04f));
  q = madd(x2, q, _mm512_set1_ps(2.26843463243900e-03f));
  q = madd(x2, q, _mm512_set1_ps(4.89352518554385e-03f));
  return _mm512_mask_blend_ps(tiny, _mm512_div_ps(p, q), x);
}

}  // namespace

__attribute__((target("avx512f"))) void lstm_cell_avx512(int hidden, float* gates, const float* b_ih,
                                                         const float* b_hh, float* c, float* h) {
  const int H = hidden;
  for (int r = 0; r < 4 * H; r += 16) {
    __m512 g = _mm512_add_ps(_mm512_loadu_ps(gates + r), _mm512_loadu_ps(b_ih + r));
    g = _mm512_add_ps(g, _mm512_loadu_ps(b_hh + r));
    if (r >= 2 * H && r < 3 * H) {
      _mm512_storeu_ps(gates + r, tanh16(g));
    } else {
      _mm512_storeu_ps(gates + r, g);
      logistic16(gates + r);
    }
  }
  for (int j = 0; j < H; j += 16) {
    const __m512 i = _mm512_loadu_ps(gates + j), f = _mm512_loadu_ps(gates + H + j);
    const __m512 g = _mm512_loadu_ps(gates + 2 * H + j), o = _mm512_loadu_ps(gates + 3 * H + j);
    const __m512 cn = _mm512_add_ps(_mm512_mul_ps(f, _mm512_loadu_ps(c + j)), _mm512_mul_ps(i, g));
    _mm512_storeu_ps(c + j, cn);
    _mm512_storeu_ps(h + j, _mm512_mul_ps(o, tanh16(cn)));
  }
}

}  // namespace isc3::nn::detail
