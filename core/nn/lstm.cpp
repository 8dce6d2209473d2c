#include "core/nn/lstm.hpp"

#include <cmath>
#include <type_traits>

#include "core/error.hpp"
#include "core/nn/gemm.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3::nn {

template <typename S>
LstmStack<S>::LstmStack(Parameters<S>& params, const std::string& prefix, int input_size, int hidden_size,
                        int num_layers, Rng& rng)
    : input_(input_size), hidden_(hidden_size) {
  if (input_size <= 0 || hidden_size <= 0 || num_layers <= 0)
    throw Error("nn: LSTM '" + prefix + "' needs positive sizes, got input " + std::to_string(input_size) +
                ", hidden " + std::to_string(hidden_size) + ", layers " + std::to_string(num_layers));
  const int H = hidden_size;
  const double bound = 1.0 / std::sqrt(double(H));
  layers_.resize(size_t(num_layers));
  for (int l = 0; l < num_layers; ++l) {
    Layer& L = layers_[size_t(l)];
    L.in = l == 0 ? input_size : H;
    const std::string sfx = "_l" + std::to_string(l);
    L.w_ih = params.add(prefix + ".weight_ih" + sfx, 4 * H, L.in);
    L.w_hh = params.add(prefix + ".weight_hh" + sfx, 4 * H, H);
    L.b_ih = params.add(prefix + ".bias_ih" + sfx, 4 * H, 1);
    L.b_hh = params.add(prefix + ".bias_hh" + sfx, 4 * H, 1);
    for (int idx : {L.w_ih, L.w_hh, L.b_ih, L.b_hh}) {
      auto v = params.value(idx);
      for (Eigen::Index k = 0; k < v.size(); ++k) v.data()[k] = S(rng.uniform(-bound, bound));
    }
    L.bias.setZero(4 * H);
  }
  gates_.setZero(4 * H);
  begin(1, 1, nullptr);
}

template <typename S>
int LstmStack<S>::tensor_index(int layer, int which) const {
  const Layer& L = layers_.at(size_t(layer));
  switch (which) {
    case 0: return L.w_ih;
    case 1: return L.w_hh;
    case 2: return L.b_ih;
    default: return L.b_hh;
  }
}

template <typename S>
void LstmStack<S>::refresh_bias(const Parameters<S>& p) {
  for (Layer& L : layers_) L.bias = p.value(L.b_ih).col(0) + p.value(L.b_hh).col(0);
}

template <typename S>
void LstmStack<S>::begin(int T, int B, const LstmState<S>* init) {
  if (T <= 0 || B <= 0) throw Error("nn: LSTM run needs T > 0 and B > 0");
  const int H = hidden_;
  const Eigen::Index TB = Eigen::Index(T) * B;
  if (init && (init->h.rows() != H || init->h.cols() != Eigen::Index(num_layers()) * B ||
               init->c.rows() != H || init->c.cols() != init->h.cols()))
    throw Error("nn: LSTM initial state is " + std::to_string(init->h.rows()) + "x" + std::to_string(init->h.cols()) +
                ", expected " + std::to_string(H) + "x" + std::to_string(num_layers() * B) + " (hidden x layers*batch)");
  for (size_t l = 0; l < layers_.size(); ++l) {
    Layer& L = layers_[l];
    if (l == 0) L.X.resize(input_, TB);
    L.G.resize(4 * H, TB);
    L.C.resize(H, TB + B);
    L.Hs.resize(H, TB + B);
    L.TC.resize(H, TB);
    if (init) {
      L.Hs.leftCols(B) = init->h.middleCols(Eigen::Index(l) * B, B);
      L.C.leftCols(B) = init->c.middleCols(Eigen::Index(l) * B, B);
    } else {
      L.Hs.leftCols(B).setZero();
      L.C.leftCols(B).setZero();
    }
  }
  steps_ = 0;
  capacity_steps_ = T;
  batch_ = B;
}

template <typename S>
void LstmStack<S>::cell_forward(Layer& L, int t) {
  const int H = hidden_, B = batch_;
  auto g = L.G.middleCols(Eigen::Index(t) * B, B);
  g.topRows(2 * H) = g.topRows(2 * H).array().logistic().matrix();
  g.middleRows(2 * H, H) = g.middleRows(2 * H, H).array().tanh().matrix();
  g.bottomRows(H) = g.bottomRows(H).array().logistic().matrix();
  auto c_prev = L.C.middleCols(Eigen::Index(t) * B, B).array();
  auto c = L.C.middleCols(Eigen::Index(t + 1) * B, B).array();
  auto tc = L.TC.middleCols(Eigen::Index(t) * B, B).array();
  c = g.middleRows(H, H).array() * c_prev + g.topRows(H).array() * g.middleRows(2 * H, H).array();
  tc = c.tanh();
  L.Hs.middleCols(Eigen::Index(t + 1) * B, B).array() = g.bottomRows(H).array() * tc;
}

template <typename S>
void LstmStack<S>::forward_sequence(const Parameters<S>& p, const Eigen::Ref<const Mat>& x, int B,
                                    const LstmState<S>* init) {
  if (x.rows() != input_ || B <= 0 || x.cols() % B != 0 || x.cols() == 0)
    throw Error("nn: LSTM sequence input is " + std::to_string(x.rows()) + "x" + std::to_string(x.cols()) +
                ", expected " + std::to_string(input_) + " x (T*" + std::to_string(B) + ")");
  const int T = int(x.cols() / B);
  begin(T, B, init);
  refresh_bias(p);
  layers_[0].X = x;
  const Eigen::Index TB = Eigen::Index(T) * B;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Layer& L = layers_[l];
    // One product for the input projection of every step; only W_hh h_{t-1} is sequential.
    if (l == 0)
      detail::gemm<S>(false, p.value(L.w_ih), false, L.X, false, L.G);
    else
      detail::gemm<S>(false, p.value(L.w_ih), false, layers_[l - 1].Hs.middleCols(B, TB), false, L.G);
    L.G.colwise() += L.bias;
    const auto W_hh = p.value(L.w_hh);
    for (int t = 0; t < T; ++t) {
      detail::gemm<S>(true, W_hh, false, L.Hs.middleCols(Eigen::Index(t) * B, B), false,
                      L.G.middleCols(Eigen::Index(t) * B, B));
      cell_forward(L, t);
    }
  }
  steps_ = T;
}

template <typename S>
typename LstmStack<S>::ConstBlock LstmStack<S>::forward_step(const Parameters<S>& p,
                                                             const Eigen::Ref<const Mat>& x_t) {
  const int B = batch_, t = steps_;
  if (t >= capacity_steps_)
    throw Error("nn: LSTM forward_step beyond the " + std::to_string(capacity_steps_) + " steps of begin()");
  if (x_t.rows() != input_ || x_t.cols() != B)
    throw Error("nn: LSTM step input is " + std::to_string(x_t.rows()) + "x" + std::to_string(x_t.cols()) +
                ", expected " + std::to_string(input_) + "x" + std::to_string(B));
  if (t == 0) refresh_bias(p);
  const Eigen::Index col = Eigen::Index(t) * B;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Layer& L = layers_[l];
    auto g = L.G.middleCols(col, B);
    if (l == 0) {
      L.X.middleCols(col, B) = x_t;
      detail::gemm<S>(false, p.value(L.w_ih), false, L.X.middleCols(col, B), false, g);
    } else {
      detail::gemm<S>(false, p.value(L.w_ih), false, layers_[l - 1].Hs.middleCols(col + B, B), false, g);
    }
    detail::gemm<S>(true, p.value(L.w_hh), false, L.Hs.middleCols(col, B), false, g);
    g.colwise() += L.bias;
    cell_forward(L, t);
  }
  steps_ = t + 1;
  const Mat& top = layers_.back().Hs;
  return ConstBlock(top, 0, col + B, hidden_, B);
}

template <typename S>
typename LstmStack<S>::ConstBlock LstmStack<S>::outputs() const {
  const Mat& top = layers_.back().Hs;
  return ConstBlock(top, 0, batch_, hidden_, Eigen::Index(steps_) * batch_);
}

template <typename S>
void LstmStack<S>::final_state(LstmState<S>& out) const {
  const int B = batch_;
  out.h.resize(hidden_, Eigen::Index(num_layers()) * B);
  out.c.resize(hidden_, Eigen::Index(num_layers()) * B);
  for (size_t l = 0; l < layers_.size(); ++l) {
    out.h.middleCols(Eigen::Index(l) * B, B) = layers_[l].Hs.middleCols(Eigen::Index(steps_) * B, B);
    out.c.middleCols(Eigen::Index(l) * B, B) = layers_[l].C.middleCols(Eigen::Index(steps_) * B, B);
  }
}

template <typename S>
Eigen::Ref<const typename LstmStack<S>::Mat> LstmStack<S>::layer_input(int layer) const {
  const Eigen::Index TB = Eigen::Index(steps_) * batch_;
  if (layer == 0) return layers_[0].X.leftCols(TB);
  return layers_[size_t(layer) - 1].Hs.middleCols(batch_, TB);
}

template <typename S>
void LstmStack<S>::begin_backward(const LstmState<S>* dfinal) {
  const int H = hidden_, B = batch_;
  if (steps_ == 0) throw Error("nn: LSTM backward before any forward step");
  if (dfinal && (dfinal->h.rows() != H || dfinal->h.cols() != Eigen::Index(num_layers()) * B ||
                 dfinal->c.rows() != H || dfinal->c.cols() != dfinal->h.cols()))
    throw Error("nn: LSTM final-state gradient has the wrong shape");
  const Eigen::Index TB = Eigen::Index(steps_) * B;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Layer& L = layers_[l];
    L.dG.resize(4 * H, TB);
    L.dX.resize(L.in, TB);
    if (dfinal) {
      L.dh = dfinal->h.middleCols(Eigen::Index(l) * B, B);
      L.dc = dfinal->c.middleCols(Eigen::Index(l) * B, B);
    } else {
      L.dh.setZero(H, B);
      L.dc.setZero(H, B);
    }
  }
  back_t_ = steps_;
}

template <typename S>
void LstmStack<S>::cell_backward(const Parameters<S>& p, Layer& L, int t,
                                 const Eigen::Ref<const Mat>* dh_from_above) {
  const int H = hidden_, B = batch_;
  const Eigen::Index col = Eigen::Index(t) * B;
  // On entry L.dh holds the recurrent part dL/dh_t from step t+1; add the part from above (if any).
  if (dh_from_above) L.dh += *dh_from_above;
  const auto g = L.G.middleCols(col, B);
  const auto i = g.topRows(H).array(), f = g.middleRows(H, H).array(), gg = g.middleRows(2 * H, H).array(),
             o = g.bottomRows(H).array();
  const auto tc = L.TC.middleCols(col, B).array();
  const auto c_prev = L.C.middleCols(col, B).array();
  auto dz = L.dG.middleCols(col, B);
  // dc_t accumulates the path through h_t and the carry from step t+1.
  L.dc.array() += L.dh.array() * o * (S(1) - tc.square());
  dz.topRows(H).array() = L.dc.array() * gg * i * (S(1) - i);
  dz.middleRows(H, H).array() = L.dc.array() * c_prev * f * (S(1) - f);
  dz.middleRows(2 * H, H).array() = L.dc.array() * i * (S(1) - gg.square());
  dz.bottomRows(H).array() = L.dh.array() * tc * o * (S(1) - o);
  L.dc.array() *= f;
  detail::gemm<S>(false, p.value(L.w_hh), true, dz, false, L.dh);
}

template <typename S>
typename LstmStack<S>::ConstBlock LstmStack<S>::backward_step(const Parameters<S>& p,
                                                              const Eigen::Ref<const Mat>& dh_top_t) {
  if (back_t_ <= 0) throw Error("nn: LSTM backward_step past the first step");
  const int B = batch_, t = --back_t_;
  if (dh_top_t.rows() != hidden_ || dh_top_t.cols() != B)
    throw Error("nn: LSTM step output gradient has the wrong shape");
  const Eigen::Index col = Eigen::Index(t) * B;
  for (size_t l = layers_.size(); l-- > 0;) {
    Layer& L = layers_[l];
    if (l + 1 == layers_.size()) {
      cell_backward(p, L, t, &dh_top_t);
    } else {
      const Eigen::Ref<const Mat> above = layers_[l + 1].dX.middleCols(col, B);
      cell_backward(p, L, t, &above);
    }
    detail::gemm<S>(false, p.value(L.w_ih), true, L.dG.middleCols(col, B), false, L.dX.middleCols(col, B));
  }
  return ConstBlock(layers_[0].dX, 0, col, input_, B);
}

template <typename S>
void LstmStack<S>::accumulate_param_grads(Parameters<S>& p, int layer) {
  Layer& L = layers_[size_t(layer)];
  const Eigen::Index TB = Eigen::Index(steps_) * batch_;
  detail::gemm<S>(true, L.dG, false, layer_input(layer), true, p.grad(L.w_ih));
  detail::gemm<S>(true, L.dG, false, L.Hs.leftCols(TB), true, p.grad(L.w_hh));
  detail::add_row_sums<S>(L.dG, p.grad(L.b_ih));
  detail::add_row_sums<S>(L.dG, p.grad(L.b_hh));
}

template <typename S>
void LstmStack<S>::end_backward(Parameters<S>& p, ParamGrads mode) {
  if (back_t_ != 0) throw Error("nn: LSTM end_backward before backward_step reached step 0");
  const int B = batch_;
  init_grad_.h.resize(hidden_, Eigen::Index(num_layers()) * B);
  init_grad_.c.resize(hidden_, Eigen::Index(num_layers()) * B);
  for (size_t l = 0; l < layers_.size(); ++l) {
    if (mode == ParamGrads::Accumulate) accumulate_param_grads(p, int(l));
    init_grad_.h.middleCols(Eigen::Index(l) * B, B) = layers_[l].dh;
    init_grad_.c.middleCols(Eigen::Index(l) * B, B) = layers_[l].dc;
  }
}

template <typename S>
void LstmStack<S>::backward_sequence(Parameters<S>& p, const Eigen::Ref<const Mat>& dh_top,
                                     const LstmState<S>* dfinal, ParamGrads mode) {
  const int B = batch_, T = steps_;
  const Eigen::Index TB = Eigen::Index(T) * B;
  if (dh_top.size() != 0 && (dh_top.rows() != hidden_ || dh_top.cols() != TB))
    throw Error("nn: LSTM output gradient is " + std::to_string(dh_top.rows()) + "x" +
                std::to_string(dh_top.cols()) + ", expected " + std::to_string(hidden_) + "x" + std::to_string(TB));
  begin_backward(dfinal);
  // Layer by layer from the top: a layer's dL/dx over all steps is the lower layer's dL/dh from above.
  for (size_t l = layers_.size(); l-- > 0;) {
    Layer& L = layers_[l];
    for (int t = T; t-- > 0;) {
      const Eigen::Index col = Eigen::Index(t) * B;
      if (l + 1 < layers_.size()) {
        const Eigen::Ref<const Mat> above = layers_[l + 1].dX.middleCols(col, B);
        cell_backward(p, L, t, &above);
      } else if (dh_top.size() != 0) {
        const Eigen::Ref<const Mat> above = dh_top.middleCols(col, B);
        cell_backward(p, L, t, &above);
      } else {
        cell_backward(p, L, t, nullptr);
      }
    }
    detail::gemm<S>(false, p.value(L.w_ih), true, L.dG, false, L.dX);
  }
  back_t_ = 0;
  end_backward(p, mode);
}

template <typename S>
void LstmStack<S>::step(const Parameters<S>& p, const Eigen::Ref<const Vec>& x, LstmState<S>& state) {
  const int H = hidden_;
  if (x.size() != input_)
    throw Error("nn: LSTM step input has " + std::to_string(x.size()) + " values, expected " + std::to_string(input_));
  if (state.h.rows() != H || state.h.cols() != num_layers() || state.c.rows() != H || state.c.cols() != num_layers())
    throw Error("nn: LSTM step state must be " + std::to_string(H) + "x" + std::to_string(num_layers()) +
                " (hidden x layers, batch 1)");
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& L = layers_[l];
    if (l == 0)
      detail::gemm<S>(false, p.value(L.w_ih), false, x, false, gates_);
    else
      detail::gemm<S>(false, p.value(L.w_ih), false, state.h.col(Eigen::Index(l) - 1), false, gates_);
    detail::gemm<S>(true, p.value(L.w_hh), false, state.h.col(Eigen::Index(l)), false, gates_);
    if constexpr (std::is_same_v<S, float>) {
      if (H % 16 == 0 && detail::has_avx512f()) {
        detail::lstm_cell_avx512(H, gates_.data(), p.value(L.b_ih).data(), p.value(L.b_hh).data(),
                                 state.c.col(Eigen::Index(l)).data(), state.h.col(Eigen::Index(l)).data());
        continue;
      }
    }
    gates_ += p.value(L.b_ih).col(0);
    gates_ += p.value(L.b_hh).col(0);
    gates_.head(2 * H) = gates_.head(2 * H).array().logistic().matrix();
    gates_.segment(2 * H, H) = gates_.segment(2 * H, H).array().tanh().matrix();
    gates_.tail(H) = gates_.tail(H).array().logistic().matrix();
    auto c = state.c.col(Eigen::Index(l)).array();
    c = gates_.segment(H, H).array() * c + gates_.head(H).array() * gates_.segment(2 * H, H).array();
    state.h.col(Eigen::Index(l)).array() = gates_.tail(H).array() * c.tanh();
  }
}

// ---------------------------------------------------------------------------------------------------

template <typename S>
Lstm<S>::Lstm(int input_size, int hidden_size, int num_layers, Rng& rng)
    : stack_(params_, "lstm", input_size, hidden_size, num_layers, rng) {
  reset();
  top_.setZero(hidden_size);
}

template <typename S>
const typename Lstm<S>::Vec& Lstm<S>::step(const Eigen::Ref<const Vec>& x) {
  return step(x, state_);
}

template <typename S>
const typename Lstm<S>::Vec& Lstm<S>::step(const Eigen::Ref<const Vec>& x, LstmState<S>& state) {
  stack_.step(params_, x, state);
  top_ = state.h.col(num_layers() - 1);
  return top_;
}

template <typename S>
LstmState<S> Lstm<S>::zero_state(int batch) const {
  LstmState<S> s;
  s.set_zero(hidden_size(), num_layers(), batch);
  return s;
}

template <typename S>
const typename Lstm<S>::Mat& Lstm<S>::forward(const Eigen::Ref<const Mat>& x, int batch, const LstmState<S>* init) {
  stack_.forward_sequence(params_, x, batch, init);
  outputs_ = stack_.outputs();
  return outputs_;
}

template <typename S>
const typename Lstm<S>::Mat& Lstm<S>::backward(const Eigen::Ref<const Mat>& dh, const LstmState<S>* dfinal,
                                               ParamGrads mode) {
  stack_.backward_sequence(params_, dh, dfinal, mode);
  return stack_.input_grad();
}

template <typename S>
LstmState<S> Lstm<S>::final_state() const {
  LstmState<S> s;
  stack_.final_state(s);
  return s;
}

template <typename S>
std::string Lstm<S>::description() const {
  return "lstm input=" + std::to_string(input_size()) + " hidden=" + std::to_string(hidden_size()) +
         " layers=" + std::to_string(num_layers());
}

template <typename S>
void Lstm<S>::save(const std::string& path) const {
  TensorFileWriter out(description());
  params_.save_into(out);
  out.write(path);
}

template <typename S>
void Lstm<S>::load(const std::string& path) {
  TensorFileReader in(path);
  params_.load_from(in);
}

template class LstmStack<float>;
template class LstmStack<double>;
template class Lstm<float>;
template class Lstm<double>;

}  // namespace isc3::nn
