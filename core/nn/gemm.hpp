#pragma once
// Internal to core/nn (not part of the API): the matrix products of the layers, C (=|+=) op(A) op(B).
// For float on CPUs with AVX2 and FMA it uses the packed kernels of gemm.cpp, chosen at run time so that
// the library itself stays built for the baseline x86-64 (the project compiles without -march flags,
// and Eigen alone would then use SSE2 only); otherwise, and for double, Eigen's products.
#include "core/nn/parameters.hpp"

namespace isc3::nn::detail {

// C (m x n, column-major, leading dimension ldc) = A B (AVX-512 tiles when available, else AVX2) (+ C if accumulate), with
// A(i, p) = a[i·a_rs + p·a_cs] (m x k) and B(p, j) = b[p·b_rs + j·b_cs] (k x n).
void gemm_f32_avx2(int m, int n, int k, const float* a, long a_rs, long a_cs, const float* b, long b_rs, long b_cs,
                   float* c, long ldc, bool accumulate);
bool has_avx2_fma();  // CPU support and kernels enabled
bool has_avx512f();
// Switches the SIMD kernels off (Eigen's products instead), e.g. to test the fallback of CPUs without AVX2.
// The environment variable ISC3_NN_SIMD=0 does the same from the start.
void set_simd_kernels_enabled(bool enabled);
// Switches the AVX-512 kernels off (AVX2 instead); ISC3_NN_AVX512=0 does the same from the start. The
// batch-1 products give bit-identical results either way.
void set_avx512_kernels_enabled(bool enabled);

// A batch-1 dense layer in one pass: y = W x + b (W m x k, column-major, contiguous), then ReLU if relu;
// the bits of gemm() followed by the bias and the activation. Returns false (and does nothing) unless the
// AVX-512 kernel applies (m a multiple of 8).
bool dense_batch1(int m, int k, const float* w, const float* x, const float* bias, float* y, bool relu);

// The element-wise part of a batch-1 LSTM step (core/nn/lstm.hpp) with AVX-512, hidden a multiple of 16:
// gates (4H, gate order i, f, g, o) holds W_ih x + W_hh h; adds b_ih, then b_hh, applies the gates'
// nonlinearities in place, c ← f ⊙ c + i ⊙ g, h ← o ⊙ tanh(c). Bit-identical to the Eigen expressions of
// LstmStack::step (cell_avx512.cpp says how). Call only when has_avx512f().
void lstm_cell_avx512(int hidden, float* gates, const float* b_ih, const float* b_hh, float* c, float* h);

// The stride is spelled out (it is Eigen::Ref's default for a matrix, so the types are unchanged): with
// the default, dependent stride argument clang 14 mangles these templates one way in the callers and
// another in the explicit instantiations of gemm.cpp, and clang builds failed to link.
template <typename S>
void gemm(bool accumulate, const Eigen::Ref<const MatX<S>, 0, Eigen::OuterStride<>>& a, bool trans_a,
          const Eigen::Ref<const MatX<S>, 0, Eigen::OuterStride<>>& b, bool trans_b,
          Eigen::Ref<MatX<S>, 0, Eigen::OuterStride<>> c);

// out (m x 1) += Σ_j a(:, j): bias gradients. A product with a ones vector, because Eigen's rowwise().sum()
// of a column-major matrix walks it with a stride.
template <typename S>
void add_row_sums(const Eigen::Ref<const MatX<S>, 0, Eigen::OuterStride<>>& a, Eigen::Ref<MatX<S>, 0, Eigen::OuterStride<>> out);

extern template void add_row_sums<float>(const Eigen::Ref<const MatX<float>>&, Eigen::Ref<MatX<float>>);
extern template void add_row_sums<double>(const Eigen::Ref<const MatX<double>>&, Eigen::Ref<MatX<double>>);
extern template void gemm<float>(bool, const Eigen::Ref<const MatX<float>>&, bool, const Eigen::Ref<const MatX<float>>&,
                                 bool, Eigen::Ref<MatX<float>>);
extern template void gemm<double>(bool, const Eigen::Ref<const MatX<double>>&, bool,
                                  const Eigen::Ref<const MatX<double>>&, bool, Eigen::Ref<MatX<double>>);

}  // namespace isc3::nn::detail
