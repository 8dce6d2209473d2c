#pragma once
// The LSTM encoder-decoder of docs/spec.md §5 (the SFR predictor): an encoder LSTM reads T inputs; a decoder LSTM
// of the same shape starts from the encoder's final state (every layer's h and c) and from the last
// input, and emits M outputs autoregressively: its input at step m is its own output of step m−1.
//   y_m = head(h_m^top) (+ y_{m−1} when residual; y_0's predecessor is x_T)
// Shapes are time-major: x (n x T·B), y (n x M·B); block t holds step t for the B sequences.
//
//   LstmEncoderDecoder<float> sfr({.input_size = 3, .hidden_size = 64, .num_layers = 3,
//                                  .input_steps = 80, .output_steps = 20}, rng);
//   const auto& y = sfr.forward(x, B);  sfr.params().zero_grad();  sfr.backward(dL_dy);  adam.step(sfr.params());
//   sfr.predict(window, prediction);    // batch 1, (3 x 80) -> (3 x 20), allocates nothing
#include <string>

#include "core/nn/layers.hpp"
#include "core/nn/lstm.hpp"

namespace isc3::nn {

struct EncoderDecoderConfig {
  int input_size = 3;     // features per step (the Touch position, mm)
  int hidden_size = 64;   // per LSTM layer
  int num_layers = 3;     // in the encoder and in the decoder
  int input_steps = 80;   // T: preallocated for; forward() accepts any T
  int output_steps = 20;  // M
  // Output = previous output + head(h): the network learns the change, holding the last value is its zero.
  bool residual = true;
};

template <typename S>
class LstmEncoderDecoder {
 public:
  using Mat = MatX<S>;
  LstmEncoderDecoder(const EncoderDecoderConfig& config, Rng& rng);

  // x (input_size x T·B) -> y (input_size x M·B), valid until the next forward(); keeps what backward needs.
  const Mat& forward(const Eigen::Ref<const Mat>& x, int batch);
  // dy = dL/dy (input_size x M·B). Adds dL/dθ into params().grads() unless InputOnly; returns dL/dx.
  const Mat& backward(const Eigen::Ref<const Mat>& dy, ParamGrads mode = ParamGrads::Accumulate);
  // Batch 1: window (input_size x T) -> out (input_size x M). Allocates nothing once T has been seen
  // (T = config.input_steps is preallocated).
  void predict(const Eigen::Ref<const Mat>& window, Eigen::Ref<Mat> out);

  const EncoderDecoderConfig& config() const { return config_; }
  Parameters<S>& params() { return params_; }
  const Parameters<S>& params() const { return params_; }
  const LstmStack<S>& encoder() const { return encoder_; }
  const LstmStack<S>& decoder() const { return decoder_; }
  const Dense<S>& head() const { return head_; }
  std::string description() const;
  void save(const std::string& path) const;
  void load(const std::string& path);

 private:
  EncoderDecoderConfig config_;
  Parameters<S> params_;
  LstmStack<S> encoder_, decoder_;
  Dense<S> head_;
  LstmState<S> encoder_final_;
  Mat y_, dy_total_, dx_, dprev_, dh_;
};

extern template class LstmEncoderDecoder<float>;
extern template class LstmEncoderDecoder<double>;

}  // namespace isc3::nn
