#pragma once
// Losses as (value, dL/dprediction) pairs, averaged over every element like PyTorch's reduction='mean'.
// Any other scalar objective is handled the same way: compute dL/doutput yourself and hand it to the
// network's backward(), e.g. the TD3 actor loss L = −mean Q(s, μ(s)):
//   critic.forward([s; μ(s)]);  dq = −1/B;  const auto& dsa = critic.backward(dq, ParamGrads::InputOnly);
//   actor.backward(dsa.bottomRows(action_dim));      // dL/dθ_actor through the critic
#include "core/nn/parameters.hpp"

namespace isc3::nn {

// mean (p − t)²; grad (if not null) = 2 (p − t) / N.
template <typename S>
S mse_loss(const MatX<S>& prediction, const MatX<S>& target, MatX<S>* grad = nullptr);

// mean of 0.5 d² for |d| ≤ δ, δ (|d| − 0.5 δ) otherwise, d = p − t (torch.nn.HuberLoss; δ = 1 is
// SmoothL1Loss); grad = clamp(d, −δ, δ) / N.
template <typename S>
S huber_loss(const MatX<S>& prediction, const MatX<S>& target, S delta, MatX<S>* grad = nullptr);

// The same with one weight per element (e.g. importance weights or a mask): mean of w ⊙ loss.
template <typename S>
S weighted_huber_loss(const MatX<S>& prediction, const MatX<S>& target, const MatX<S>& weight, S delta,
                      MatX<S>* grad = nullptr);

}  // namespace isc3::nn
