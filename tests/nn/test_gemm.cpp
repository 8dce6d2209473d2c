// The float product kernels (AVX-512 / AVX2, chosen at run time) against double-precision Eigen, for every
// transpose case and for shapes that cross every tile and block edge; and a float network against the same
// network in double.
#include <gtest/gtest.h>

#include <cstring>

#include "core/nn/gemm.hpp"
#include "core/nn/nn.hpp"
#include "core/rng.hpp"
#include "gradcheck.hpp"

namespace isc3::nn {
namespace {

void check_products_against_double() {
  Rng rng(1);
  const int shapes[][3] = {{1, 1, 1},   {16, 6, 3},   {17, 7, 5},    {33, 13, 300},  {256, 1, 64},
                           {3, 1, 80},  {64, 1, 256}, {7, 1, 13},  {255, 1030, 9}, {64, 5, 1030}, {300, 40, 257}, {5, 2000, 3}};
  for (const auto& s : shapes) {
    const int m = s[0], n = s[1], k = s[2];
    for (int ta = 0; ta < 2; ++ta) {
      for (int tb = 0; tb < 2; ++tb) {
        for (int acc = 0; acc < 2; ++acc) {
          const MatX<double> a = testing::random_matrix(ta ? k : m, ta ? m : k, rng);
          const MatX<double> b = testing::random_matrix(tb ? n : k, tb ? k : n, rng);
          const MatX<double> c0 = testing::random_matrix(m, n, rng);
          const MatX<double> opa = ta ? MatX<double>(a.transpose()) : a;
          const MatX<double> opb = tb ? MatX<double>(b.transpose()) : b;
          const MatX<double> expected = (acc ? c0 : MatX<double>::Zero(m, n)) + opa * opb;
          MatX<float> c = c0.cast<float>();
          detail::gemm<float>(acc, a.cast<float>(), ta, b.cast<float>(), tb, c);
          const double err = (c.cast<double>() - expected).cwiseAbs().maxCoeff();
          EXPECT_LT(err, 1e-5 * std::sqrt(double(k)) * 4)
              << m << "x" << n << "x" << k << " ta=" << ta << " tb=" << tb << " acc=" << acc;
        }
      }
    }
  }
}

TEST(NnGemm, FloatKernelsMatchDoubleProducts) { check_products_against_double(); }

TEST(NnGemm, ProductIntoBlocksLeavesNeighboursAlone) {
  Rng rng(2);
  MatX<float> big = MatX<float>::Constant(40, 30, 7.0f);
  const MatX<double> a = testing::random_matrix(20, 9, rng), b = testing::random_matrix(9, 11, rng);
  detail::gemm<float>(false, a.cast<float>(), false, b.cast<float>(), false, big.block(3, 4, 20, 11));
  EXPECT_LT((big.block(3, 4, 20, 11).cast<double>() - a * b).cwiseAbs().maxCoeff(), 1e-5);
  big.block(3, 4, 20, 11).setConstant(7.0f);
  EXPECT_EQ((big.array() == 7.0f).count(), 40 * 30);
}

void check_float_network_against_double() {
  EncoderDecoderConfig cfg;
  cfg.hidden_size = 20;
  cfg.num_layers = 2;
  cfg.input_steps = 12;
  cfg.output_steps = 6;
  Rng r1(3), r2(3);
  LstmEncoderDecoder<double> d(cfg, r1);
  LstmEncoderDecoder<float> f(cfg, r2);
  f.params().values() = d.params().values().cast<float>();
  Rng rng(4);
  const int B = 37;
  const MatX<double> x = testing::random_matrix(3, cfg.input_steps * B, rng);
  const MatX<double> R = testing::random_matrix(3, cfg.output_steps * B, rng);
  const MatX<double> yd = d.forward(x, B);
  const MatX<float> yf = f.forward(x.cast<float>(), B);
  EXPECT_LT((yf.cast<double>() - yd).cwiseAbs().maxCoeff(), 1e-4);
  d.params().zero_grad();
  f.params().zero_grad();
  const MatX<double> dxd = d.backward(R);
  const MatX<float> dxf = f.backward(R.cast<float>());
  EXPECT_LT(testing::relative_error(f.params().grads().cast<double>(), d.params().grads()), 1e-4);
  EXPECT_LT((dxf.cast<double>() - dxd).cwiseAbs().maxCoeff() / dxd.cwiseAbs().maxCoeff(), 1e-4);
}

TEST(NnGemm, FloatEncoderDecoderMatchesDouble) { check_float_network_against_double(); }

// What a CPU without AVX2 runs: Eigen's float products.
TEST(NnGemm, EigenFallbackMatchesToo) {
  detail::set_simd_kernels_enabled(false);
  EXPECT_FALSE(detail::has_avx2_fma());
  check_products_against_double();
  check_float_network_against_double();
  detail::set_simd_kernels_enabled(true);
}


// Batch-1 products (the control loop's) give the same bits with the AVX-512 and the AVX2 kernels:
// the per-slot networks' outputs do not depend on the CPU's vector width. Sizes of the policies,
// MINE and the SFR's gates, an odd tail, more rows than one pass holds, accumulation, strided x.
TEST(NnGemm, BatchOneKernelsAgreeBitForBit) {
  if (!detail::has_avx512f()) GTEST_SKIP() << "no AVX-512 on this CPU";
  Rng rng(11);
  const int sizes[][2] = {{64, 3}, {64, 6}, {128, 64}, {128, 128}, {64, 128}, {3, 64}, {1, 64}, {2, 64},
                          {256, 3}, {256, 64}, {20, 7}, {13, 5}, {300, 50}, {600, 33}};
  for (const auto& sz : sizes)
    for (bool accumulate : {false, true})
      for (int stride : {1, 3}) {
        const int m = sz[0], k = sz[1];
        MatX<float> a(m, k), xs(stride, k), y0(m, 1);
        for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = float(rng.uniform(-1, 1));
        for (Eigen::Index i = 0; i < xs.size(); ++i) xs.data()[i] = float(rng.uniform(-1, 1));
        for (Eigen::Index i = 0; i < y0.size(); ++i) y0.data()[i] = float(rng.uniform(-1, 1));
        MatX<float> y512 = y0, y2 = y0;
        detail::gemm_f32_avx2(m, 1, k, a.data(), 1, m, xs.data(), stride, 1, y512.data(), m, accumulate);
        detail::set_avx512_kernels_enabled(false);
        detail::gemm_f32_avx2(m, 1, k, a.data(), 1, m, xs.data(), stride, 1, y2.data(), m, accumulate);
        detail::set_avx512_kernels_enabled(true);
        EXPECT_EQ(0, std::memcmp(y512.data(), y2.data(), sizeof(float) * size_t(m)))
            << m << "x" << k << " accumulate " << accumulate << " stride " << stride
            << ": max difference " << (y512 - y2).cwiseAbs().maxCoeff();
      }
}

// The batch-1 LSTM step with the AVX-512 cell (gates, c and h in 16 lanes) gives Eigen's bits. The weights
// are scaled up (x8, x40) so that gate inputs reach Eigen's other branches (logistic below −9, where it
// takes its exponential, and above its cut-off; tanh beyond its clamp), and every 7th input is tiny.
TEST(NnGemm, LstmStepAvx512CellAgreesBitForBit) {
  if (!detail::has_avx512f()) GTEST_SKIP() << "no AVX-512 on this CPU";
  for (float scale : {1.0f, 8.0f, 40.0f}) {
    Rng rng(5);
    Lstm<float> lstm(3, 64, 3, rng);
    lstm.params().values() *= scale;
    LstmState<float> fast = lstm.zero_state(), eigen = lstm.zero_state();
    for (int t = 0; t < 200; ++t) {
      VecX<float> x(3);
      for (int i = 0; i < 3; ++i) x[i] = float(rng.uniform(-2, 2)) * (t % 7 == 0 ? 1e-5f : 1.0f);
      lstm.step(x, fast);
      detail::set_avx512_kernels_enabled(false);
      lstm.step(x, eigen);
      detail::set_avx512_kernels_enabled(true);
      ASSERT_EQ(0, std::memcmp(fast.h.data(), eigen.h.data(), sizeof(float) * size_t(fast.h.size())))
          << "scale " << scale << " step " << t << ": h differs by " << (fast.h - eigen.h).cwiseAbs().maxCoeff();
      ASSERT_EQ(0, std::memcmp(fast.c.data(), eigen.c.data(), sizeof(float) * size_t(fast.c.size())))
          << "scale " << scale << " step " << t;
    }
  }
}

// The per-slot networks (policies, MINE: 64-128-128-64, ReLU) through the one-pass AVX-512 layer give the
// bits of the layer-by-layer path (product, bias, activation).
TEST(NnGemm, MlpInferOnePassAgreesBitForBit) {
  if (!detail::has_avx512f()) GTEST_SKIP() << "no AVX-512 on this CPU";
  for (int in : {3, 5, 6})
    for (Activation out : {Activation::Identity, Activation::Tanh}) {
      Rng rng{uint64_t(in)};
      Mlp<float> net({in, 64, 128, 128, 64, in == 3 ? 3 : 1}, Activation::Relu, out, rng);
      auto buffers = net.make_buffers();
      for (int t = 0; t < 50; ++t) {
        VecX<float> x(in);
        for (int i = 0; i < in; ++i) x[i] = float(rng.uniform(-3, 3));
        const VecX<float> fast = net.infer(x, buffers);
        detail::set_avx512_kernels_enabled(false);
        const VecX<float> slow = net.infer(x, buffers);
        detail::set_avx512_kernels_enabled(true);
        ASSERT_EQ(0, std::memcmp(fast.data(), slow.data(), sizeof(float) * size_t(fast.size())))
            << net.description() << ": differs by " << (fast - slow).cwiseAbs().maxCoeff();
      }
    }
}

}  // namespace
}  // namespace isc3::nn
