#include "core/nn/encoder_decoder.hpp"

#include "core/error.hpp"
#include "core/nn/gemm.hpp"
#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3::nn {

template <typename S>
LstmEncoderDecoder<S>::LstmEncoderDecoder(const EncoderDecoderConfig& config, Rng& rng) : config_(config) {
  if (config.input_steps <= 0 || config.output_steps <= 0)
    throw Error("nn: encoder-decoder needs input_steps > 0 and output_steps > 0");
  encoder_ = LstmStack<S>(params_, "encoder", config.input_size, config.hidden_size, config.num_layers, rng);
  decoder_ = LstmStack<S>(params_, "decoder", config.input_size, config.hidden_size, config.num_layers, rng);
  head_ = Dense<S>(params_, "head", config.hidden_size, config.input_size, rng);
  // Size every buffer for batch 1 so that predict() never allocates.
  const Mat window = Mat::Zero(config.input_size, config.input_steps);
  forward(window, 1);
}

template <typename S>
std::string LstmEncoderDecoder<S>::description() const {
  return "lstm-encoder-decoder input=" + std::to_string(config_.input_size) +
         " hidden=" + std::to_string(config_.hidden_size) + " layers=" + std::to_string(config_.num_layers) +
         " T=" + std::to_string(config_.input_steps) + " M=" + std::to_string(config_.output_steps) +
         (config_.residual ? " residual" : "");
}

template <typename S>
const typename LstmEncoderDecoder<S>::Mat& LstmEncoderDecoder<S>::forward(const Eigen::Ref<const Mat>& x, int B) {
  const int n = config_.input_size, M = config_.output_steps;
  if (B <= 0 || x.rows() != n || x.cols() == 0 || x.cols() % B != 0)
    throw Error("nn: " + description() + ": input is " + std::to_string(x.rows()) + "x" + std::to_string(x.cols()) +
                ", expected " + std::to_string(n) + " x (T*" + std::to_string(B) + ")");
  const Eigen::Index T = x.cols() / B;
  encoder_.forward_sequence(params_, x, B, nullptr);
  encoder_.final_state(encoder_final_);
  decoder_.begin(M, B, &encoder_final_);
  y_.resize(n, Eigen::Index(M) * B);
  for (int m = 0; m < M; ++m) {
    const Eigen::Index col = Eigen::Index(m) * B;
    const Eigen::Ref<const Mat> prev = m == 0 ? Eigen::Ref<const Mat>(x.middleCols((T - 1) * B, B))
                                              : Eigen::Ref<const Mat>(y_.middleCols(col - B, B));
    const auto h = decoder_.forward_step(params_, prev);
    head_.forward(params_, h, y_.middleCols(col, B));
    if (config_.residual) y_.middleCols(col, B) += prev;
  }
  return y_;
}

template <typename S>
const typename LstmEncoderDecoder<S>::Mat& LstmEncoderDecoder<S>::backward(const Eigen::Ref<const Mat>& dy,
                                                                           ParamGrads mode) {
  const int M = config_.output_steps, B = decoder_.batch();
  if (dy.rows() != y_.rows() || dy.cols() != y_.cols())
    throw Error("nn: " + description() + ": output gradient is " + std::to_string(dy.rows()) + "x" +
                std::to_string(dy.cols()) + ", the last output was " + std::to_string(y_.rows()) + "x" +
                std::to_string(y_.cols()));
  dy_total_.resize(dy.rows(), dy.cols());
  dprev_.setZero(dy.rows(), B);  // dL/dy_m through the decoder input of step m+1
  dh_.resize(config_.hidden_size, B);
  decoder_.begin_backward(nullptr);
  const auto W_head = params_.value(head_.weight_index());
  for (int m = M; m-- > 0;) {
    const Eigen::Index col = Eigen::Index(m) * B;
    dy_total_.middleCols(col, B) = dy.middleCols(col, B) + dprev_;
    detail::gemm<S>(false, W_head, true, dy_total_.middleCols(col, B), false, dh_);
    const auto dx_m = decoder_.backward_step(params_, dh_);  // dL/d(decoder input at m) = dL/dy_{m-1}
    if (config_.residual)
      dprev_ = dx_m + dy_total_.middleCols(col, B);
    else
      dprev_ = dx_m;
  }
  decoder_.end_backward(params_, mode);
  if (mode == ParamGrads::Accumulate) head_.backward_params(params_, decoder_.outputs(), dy_total_);
  encoder_.backward_sequence(params_, Mat(), &decoder_.init_grad(), mode);
  dx_ = encoder_.input_grad();
  const Eigen::Index T = dx_.cols() / B;
  dx_.middleCols((T - 1) * B, B) += dprev_;  // x_T was the decoder's first input
  return dx_;
}

template <typename S>
void LstmEncoderDecoder<S>::predict(const Eigen::Ref<const Mat>& window, Eigen::Ref<Mat> out) {
  if (out.rows() != config_.input_size || out.cols() != config_.output_steps)
    throw Error("nn: " + description() + ": prediction buffer is " + std::to_string(out.rows()) + "x" +
                std::to_string(out.cols()) + ", expected " + std::to_string(config_.input_size) + "x" +
                std::to_string(config_.output_steps));
  out = forward(window, 1);
}

template <typename S>
void LstmEncoderDecoder<S>::save(const std::string& path) const {
  TensorFileWriter out(description());
  params_.save_into(out);
  out.write(path);
}

template <typename S>
void LstmEncoderDecoder<S>::load(const std::string& path) {
  TensorFileReader in(path);
  params_.load_from(in);
}

template class LstmEncoderDecoder<float>;
template class LstmEncoderDecoder<double>;

}  // namespace isc3::nn
