// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "torch_support_impl.h"

namespace csipos::nn {

namespace detail {

network::network(const network_config& c, std::int64_t num_features, std::int64_t num_outputs) {
  const auto& h = c.hidden;
  l1 = register_module("l1", torch::nn::Linear(num_features, h[0]));
  bn1 = register_module("bn1", torch::nn::BatchNorm1d(h[0]));
  l2 = register_module("l2", torch::nn::Linear(h[0], h[1]));
  bn2 = register_module("bn2", torch::nn::BatchNorm1d(h[1]));
  l3 = register_module("l3", torch::nn::Linear(h[1], h[2]));
  l4 = register_module("l4", torch::nn::Linear(h[2], h[3]));
  l5 = register_module("l5", torch::nn::Linear(h[3], h[4]));
  l6 = register_module("l6", torch::nn::Linear(h[4], num_outputs));
}

torch::Tensor network::forward(torch::Tensor x) {
  x = torch::relu(bn1->forward(l1->forward(x)));
  x = torch::relu(bn2->forward(l2->forward(x)));
  x = torch::relu(l3->forward(x));
  x = torch::relu(l4->forward(x));
  x = torch::relu(l5->forward(x));
  return l6->forward(x);
}

void glorot_initialise(network& net) {
  torch::NoGradGuard no_grad;
  for (auto* layer : {&net.l1, &net.l2, &net.l3, &net.l4, &net.l5, &net.l6}) {
    torch::nn::init::xavier_uniform_((*layer)->weight);
    torch::nn::init::zeros_((*layer)->bias);
  }
}

torch::Tensor bce_softmax_loss(const torch::Tensor& logits, const torch::Tensor& targets) {
  const auto log_q = torch::log_softmax(logits, 1);
  // log(1 - q) = log(-expm1(log q)); the clamp keeps it finite when one logit dominates so
  // much that q rounds to 1 (log q = 0).
  const auto log_not_q = torch::log(-torch::expm1(log_q.clamp_max(-1e-12)));
  return -(targets * log_q + (1.0 - targets) * log_not_q).mean();
}

}  // namespace detail

double bce_loss(std::span<const float> logits, std::span<const float> targets, std::size_t n,
                std::size_t k) {
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  auto z = torch::from_blob(const_cast<float*>(logits.data()), {static_cast<long>(n), static_cast<long>(k)},
                            torch::kFloat32).to(torch::kFloat64);
  auto p = torch::from_blob(const_cast<float*>(targets.data()), {static_cast<long>(n), static_cast<long>(k)},
                            torch::kFloat32).to(opts);
  return detail::bce_softmax_loss(z, p).item<double>();
}

}  // namespace csipos::nn
