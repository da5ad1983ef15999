// SPDX-License-Identifier: MIT
// The Torch side of the nn module: the network and the losses. Private to src/nn (and the nn
// tests); everything else sees csipos/nn/model.h only.
#pragma once

#include "csipos/nn/model.h"

#include <torch/torch.h>

namespace csipos::nn::detail {

/// Six linear layers; BatchNorm after linear 1 and 2; ReLU after the first five. forward()
/// returns logits (probmap) or coordinates (coords).
struct network : torch::nn::Module {
  network(const network_config& config, std::int64_t num_features, std::int64_t num_outputs);
  torch::Tensor forward(torch::Tensor x);

  torch::nn::Linear l1{nullptr}, l2{nullptr}, l3{nullptr}, l4{nullptr}, l5{nullptr}, l6{nullptr};
  torch::nn::BatchNorm1d bn1{nullptr}, bn2{nullptr};
};

/// Glorot-uniform weights, zero biases (Keras' defaults, as the paper used).
void glorot_initialise(network& net);

/// BCE between softmax(logits) and targets [n, K], averaged over n and K, stable at saturated
/// logits: log q = log_softmax, log(1 - q) = log(-expm1(min(log q, -1e-12))).
torch::Tensor bce_softmax_loss(const torch::Tensor& logits, const torch::Tensor& targets);

}  // namespace csipos::nn::detail
