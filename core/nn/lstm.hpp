#pragma once
// Stacked LSTM with PyTorch's gate layout and initialisation, forward and backpropagation through time.
//
// Per layer l (input size n_l, hidden size H), gate rows in the order i, f, g, o as in torch.nn.LSTM:
//   z_t = W_ih x_t + b_ih + W_hh h_{t-1} + b_hh        W_ih (4H x n_l), W_hh (4H x H), b (4H x 1)
//   i = σ(z_i), f = σ(z_f), g = tanh(z_g), o = σ(z_o)
//   c_t = f ⊙ c_{t-1} + i ⊙ g,   h_t = o ⊙ tanh(c_t)
// Layer l > 0 reads layer l−1's h_t. All tensors are initialised uniform in ±1/sqrt(H) (PyTorch) and
// named like PyTorch's ("weight_ih_l0", ...), under a prefix.
//
// Sequences are column-major and time-major: a batch of B sequences of T steps is one (n x T·B)
// matrix whose columns [t·B, (t+1)·B) hold step t.
#include <string>
#include <vector>

#include "core/nn/parameters.hpp"

namespace isc3 {
class Rng;
}

namespace isc3::nn {

// Recurrent state of a stack: h and c are (H x layers·B); layer l's batch is columns [l·B, (l+1)·B).
// At batch 1 that is one column per layer.
template <typename S>
struct LstmState {
  MatX<S> h, c;
  void set_zero(int hidden, int layers, int batch) {
    h.setZero(hidden, Eigen::Index(layers) * batch);
    c.setZero(hidden, Eigen::Index(layers) * batch);
  }
};

// The LSTM stack as a part of a network: its tensors live in a Parameters buffer owned by the network,
// which passes it to every call. Holds the caches of one run (forward, then backward).
template <typename S>
class LstmStack {
 public:
  using Mat = MatX<S>;
  using Vec = VecX<S>;
  using ConstBlock = Eigen::Block<const Mat>;

  LstmStack() = default;
  LstmStack(Parameters<S>& params, const std::string& prefix, int input_size, int hidden_size, int num_layers,
            Rng& rng);

  int input_size() const { return input_; }
  int hidden_size() const { return hidden_; }
  int num_layers() const { return int(layers_.size()); }
  // Index of a layer's tensors in the Parameters: weight_ih, weight_hh, bias_ih, bias_hh.
  int tensor_index(int layer, int which) const;

  // ---- Training path: a run of up to T steps at batch B, then its backward ----
  // Prepares the caches (allocates only when T or B change) and sets the initial state (zero if null).
  void begin(int T, int B, const LstmState<S>* init);
  // A whole sequence x (input x T·B), layer by layer, one input-projection product per layer.
  void forward_sequence(const Parameters<S>& p, const Eigen::Ref<const Mat>& x, int B, const LstmState<S>* init);
  // One step of all layers after begin() (autoregressive decoding); returns the top h_t (H x B).
  ConstBlock forward_step(const Parameters<S>& p, const Eigen::Ref<const Mat>& x_t);
  int steps() const { return steps_; }
  int batch() const { return batch_; }
  ConstBlock outputs() const;                  // top-layer h_1..h_T, (H x T·B)
  void final_state(LstmState<S>& out) const;  // (h_T, c_T) of every layer

  // BPTT over the whole run. dh_top: dL/d outputs() (H x T·B), or an empty matrix for none; dfinal:
  // dL/d final state, or null. Adds dL/dθ (unless InputOnly); then input_grad() and init_grad() hold
  // dL/dx (input x T·B) and dL/d initial state.
  void backward_sequence(Parameters<S>& p, const Eigen::Ref<const Mat>& dh_top, const LstmState<S>* dfinal,
                         ParamGrads mode);
  // The same in steps, newest first, for a decoder whose outputs feed its next inputs:
  //   begin_backward(dfinal); for t = T−1..0: dx_t = backward_step(p, dh_top_t); end_backward(p, mode);
  void begin_backward(const LstmState<S>* dfinal);
  ConstBlock backward_step(const Parameters<S>& p, const Eigen::Ref<const Mat>& dh_top_t);  // returns dL/dx_t
  void end_backward(Parameters<S>& p, ParamGrads mode);
  const Mat& input_grad() const { return layers_.front().dX; }
  const LstmState<S>& init_grad() const { return init_grad_; }

  // ---- Inference: one step at batch 1 on an explicit state (H x layers); allocates nothing ----
  void step(const Parameters<S>& p, const Eigen::Ref<const Vec>& x, LstmState<S>& state);

 private:
  struct Layer {
    int w_ih = -1, w_hh = -1, b_ih = -1, b_hh = -1, in = 0;
    Vec bias;      // b_ih + b_hh, refreshed at the start of each run
    Mat X;         // layer 0 only: its input (input x T·B)
    Mat G;         // gates after their nonlinearities (4H x T·B)
    Mat C, Hs;     // c and h with the initial state in block 0 (H x (T+1)·B)
    Mat TC;        // tanh(c_t) (H x T·B)
    Mat dG;        // dL/dz (4H x T·B)
    Mat dX;        // dL/d this layer's input (in x T·B)
    Mat dh, dc;    // carries of the backward pass (H x B)
  };
  void refresh_bias(const Parameters<S>& p);
  void cell_forward(Layer& L, int t);
  void cell_backward(const Parameters<S>& p, Layer& L, int t, const Eigen::Ref<const Mat>* dh_from_above);
  void accumulate_param_grads(Parameters<S>& p, int layer);
  Eigen::Ref<const Mat> layer_input(int layer) const;  // (n_l x steps·B)

  int input_ = 0, hidden_ = 0;
  int steps_ = 0, capacity_steps_ = 0, batch_ = 0, back_t_ = 0;  // capacity: T of begin()
  std::vector<Layer> layers_;
  LstmState<S> init_grad_;
  Vec gates_;  // single-step scratch (4H)
};

// A stacked LSTM network that owns its parameters: single-step stateful inference and sequence training.
//
//   Lstm<float> lstm(3, 64, 3, rng);
//   lstm.reset();  const auto& h = lstm.step(x_t);        // one step, internal state, no allocation
//   lstm.step(x_t, my_state);                              // one step on an explicit state
//   const auto& hs = lstm.forward(xs, B);                  // xs (3 x T·B) -> hs (64 x T·B)
//   lstm.backward(dL_dhs);                                 // BPTT; dL/dθ into params().grads()
template <typename S>
class Lstm {
 public:
  using Mat = MatX<S>;
  using Vec = VecX<S>;

  Lstm(int input_size, int hidden_size, int num_layers, Rng& rng);

  const Vec& step(const Eigen::Ref<const Vec>& x);                 // advances state(); returns top h
  const Vec& step(const Eigen::Ref<const Vec>& x, LstmState<S>& state);
  void reset() { state_.set_zero(hidden_size(), num_layers(), 1); }
  LstmState<S>& state() { return state_; }
  const LstmState<S>& state() const { return state_; }
  LstmState<S> zero_state(int batch = 1) const;

  // Sequence path: x (input x T·B); returns the top-layer outputs (H x T·B).
  const Mat& forward(const Eigen::Ref<const Mat>& x, int batch, const LstmState<S>* init = nullptr);
  // dh: dL/d outputs (H x T·B) or empty; dfinal: dL/d final state or null. Returns dL/dx (input x T·B).
  const Mat& backward(const Eigen::Ref<const Mat>& dh, const LstmState<S>* dfinal = nullptr,
                      ParamGrads mode = ParamGrads::Accumulate);
  LstmState<S> final_state() const;
  const LstmState<S>& init_grad() const { return stack_.init_grad(); }

  int input_size() const { return stack_.input_size(); }
  int hidden_size() const { return stack_.hidden_size(); }
  int num_layers() const { return stack_.num_layers(); }
  Parameters<S>& params() { return params_; }
  const Parameters<S>& params() const { return params_; }
  const LstmStack<S>& stack() const { return stack_; }
  std::string description() const;  // "lstm input=3 hidden=64 layers=3"
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  Parameters<S> params_;
  LstmStack<S> stack_;
  LstmState<S> state_;
  Mat outputs_;
  Vec top_;
};

extern template class LstmStack<float>;
extern template class LstmStack<double>;
extern template class Lstm<float>;
extern template class Lstm<double>;

}  // namespace isc3::nn
