// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/half.h"
#include "csipos/core/rng.h"
#include "csipos/nn/dense_network.h"
#include "csipos/nn/model.h"
#include "nn/torch_support_impl.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include <unistd.h>

#include <cmath>
#include <fstream>

namespace csipos::nn {
namespace {

using testing::HasSubstr;

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("csipos-nn-" + std::to_string(::getpid()) + "-" + name);
}

TEST(bce_loss, equals_the_hand_computed_value) {
  // K = 3, logits (1, 2, 3): q = softmax; target (0.2, 0.8, 0).
  const std::vector<float> z{1, 2, 3}, p{0.2f, 0.8f, 0.0f};
  const double s = std::exp(1.0) + std::exp(2.0) + std::exp(3.0);
  double expected = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double q = std::exp(z[k]) / s;
    expected -= p[k] * std::log(q) + (1 - p[k]) * std::log(1 - q);
  }
  expected /= 3.0;
  EXPECT_NEAR(bce_loss(z, p, 1, 3), expected, 1e-6);
  // Two equal logits, one-hot target: -(log 0.5 + log 0.5) / 2 = ln 2.
  EXPECT_NEAR(bce_loss(std::vector<float>{0, 0}, std::vector<float>{1, 0}, 1, 2), std::log(2.0), 1e-7);
}

TEST(bce_loss, is_finite_at_saturated_logits) {
  const std::vector<float> z{1000, -1000, 0}, p{0, 1, 0};
  const double loss = bce_loss(z, p, 1, 3);
  EXPECT_TRUE(std::isfinite(loss));
  EXPECT_GT(loss, 100.0);  // confidently wrong is expensive
  // And the gradient is finite too.
  auto logits = torch::tensor({1000.0f, -1000.0f, 0.0f}).reshape({1, 3}).set_requires_grad(true);
  detail::bce_softmax_loss(logits, torch::tensor({0.0f, 1.0f, 0.0f}).reshape({1, 3})).backward();
  EXPECT_TRUE(torch::isfinite(logits.grad()).all().item<bool>());
}

TEST(network, gradients_match_central_differences) {
  torch::manual_seed(3);
  network_config c{.hidden = {6, 5, 5, 4, 4}};
  detail::network net(c, 3, 7);
  detail::glorot_initialise(net);
  net.to(torch::kFloat64);
  net.train();
  const auto x = torch::randn({8, 3}, torch::kFloat64);
  const auto p = torch::softmax(torch::randn({8, 7}, torch::kFloat64), 1);
  auto loss_of = [&] { return detail::bce_softmax_loss(net.forward(x), p); };
  net.zero_grad();
  loss_of().backward();
  for (auto* w : {&net.l1->weight, &net.l3->weight, &net.l6->weight}) {
    auto grad = w->grad().clone();
    torch::NoGradGuard no_grad;
    for (int i = 0; i < 4; ++i) {
      const auto flat = w->view({-1});
      const double h = 1e-6, original = flat[i].item<double>();
      flat[i] = original + h;
      const double up = loss_of().item<double>();
      flat[i] = original - h;
      const double down = loss_of().item<double>();
      flat[i] = original;
      EXPECT_NEAR(grad.view({-1})[i].item<double>(), (up - down) / (2 * h), 1e-6);
    }
  }
}

// A smooth learnable map: 64 random Fourier features of a position in [0, 1]^2.
struct toy_problem {
  std::vector<float> features;
  std::vector<double> positions;
  std::size_t n;
};

toy_problem make_toy(std::size_t n, std::uint64_t seed) {
  rng w(99), r(seed);  // fixed feature map, random positions
  std::vector<double> freq(64 * 2), phase(64);
  for (auto& f : freq) f = 4.0 * w.normal();
  for (auto& ph : phase) ph = w.uniform(0, 6.283);
  toy_problem t{{}, {}, n};
  for (std::size_t i = 0; i < n; ++i) {
    const double x = r.uniform(), y = r.uniform();
    t.positions.push_back(x);
    t.positions.push_back(y);
    for (int k = 0; k < 64; ++k) t.features.push_back(static_cast<float>(std::cos(freq[2 * k] * x + freq[2 * k + 1] * y + phase[k])));
  }
  return t;
}

// Bilinear targets on a 6 x 6 grid over the unit square.
std::vector<float> bilinear_targets(const std::vector<double>& pos, std::vector<double>& grid) {
  grid.clear();
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) grid.push_back(i / 5.0), grid.push_back(j / 5.0);
  std::vector<float> t(pos.size() / 2 * 36, 0.0f);
  for (std::size_t s = 0; s < pos.size() / 2; ++s) {
    const double u = pos[2 * s] * 5, v = pos[2 * s + 1] * 5;
    const int i = std::min(4, int(u)), j = std::min(4, int(v));
    const double fu = u - i, fv = v - j;
    t[s * 36 + i * 6 + j] += float((1 - fu) * (1 - fv));
    t[s * 36 + (i + 1) * 6 + j] += float(fu * (1 - fv));
    t[s * 36 + i * 6 + j + 1] += float((1 - fu) * fv);
    t[s * 36 + (i + 1) * 6 + j + 1] += float(fu * fv);
  }
  return t;
}

double mean_error(const positioning_model& m, const toy_problem& test, const std::vector<double>& grid) {
  std::vector<float> out(test.n * m.num_outputs());
  m.predict(test.features, test.n, out);
  double sum = 0.0;
  for (std::size_t s = 0; s < test.n; ++s) {
    double x = 0, y = 0;
    if (m.config().output == output_kind::probmap) {
      for (std::size_t k = 0; k < 36; ++k) x += out[s * 36 + k] * grid[2 * k], y += out[s * 36 + k] * grid[2 * k + 1];
    } else {
      x = out[2 * s], y = out[2 * s + 1];
    }
    sum += std::hypot(x - test.positions[2 * s], y - test.positions[2 * s + 1]);
  }
  return sum / static_cast<double>(test.n);
}

TEST(positioning_model, learns_a_toy_map_to_a_stated_error) {
  const auto train = make_toy(3000, 1), test = make_toy(500, 2);
  std::vector<double> grid;
  const auto targets = bilinear_targets(train.positions, grid);
  const training_config tc{.epochs = 25, .batch_size = 64, .learning_rate = 2e-3, .validation_fraction = 0.1, .patience = 0, .threads = 2};
  for (auto output : {output_kind::probmap, output_kind::coords}) {
    positioning_model m({.output = output, .hidden = {128, 128, 64, 64, 64}}, 64,
                        output == output_kind::probmap ? 36 : 2, grid, 5);
    const training_data data{3000, 64, train.features, targets, train.positions, 2, {}};
    const auto report = m.train(data, tc);
    EXPECT_EQ(report.num_validation, 300u);
    // Guessing the centre gives 0.38 m; a working pipeline gets well under 5 cm on this map.
    const double error = mean_error(m, test, grid);
    EXPECT_LT(error, 0.05) << to_string(output);
    EXPECT_LT(report.epochs.back().train_loss, report.epochs.front().train_loss);
  }
}

// bf16 rounds only the products' inputs: it learns the same map to the same stated error, and
// the report says which precision ran (auto: bf16 exactly where the CPU has it natively).
TEST(positioning_model, bf16_products_learn_the_toy_map_as_float_does) {
  EXPECT_EQ(resolve(training_precision::automatic),
            cpu_has_native_bf16() ? training_precision::bf16 : training_precision::f32);
  EXPECT_EQ(resolve(training_precision::f32), training_precision::f32);
  EXPECT_EQ(training_precision_from_string(to_string(training_precision::automatic)), training_precision::automatic);
  EXPECT_THAT([] { training_precision_from_string("fp16"); },
              testing::ThrowsMessage<error>(testing::HasSubstr("unknown precision 'fp16'; must be auto, f32 or bf16")));
  const auto train = make_toy(3000, 1), test = make_toy(500, 2);
  std::vector<double> grid;
  const auto targets = bilinear_targets(train.positions, grid);
  double error_of[2] = {0, 0}, loss_of[2] = {0, 0};
  for (const auto precision : {training_precision::f32, training_precision::bf16}) {
    positioning_model m({.hidden = {128, 128, 64, 64, 64}}, 64, 36, grid, 5);
    const training_data data{3000, 64, train.features, targets, train.positions, 2, {}};
    const training_config tc{.epochs = 25, .batch_size = 64, .learning_rate = 2e-3, .patience = 0,
                             .precision = precision, .threads = 2};
    const auto report = m.train(data, tc);
    EXPECT_EQ(report.precision, precision);
    error_of[precision == training_precision::bf16] = mean_error(m, test, grid);
    loss_of[precision == training_precision::bf16] = report.epochs.back().train_loss;
  }
  // The products really ran in another format: bf16 rounding moves the loss curve.
  EXPECT_NE(loss_of[0], loss_of[1]);
  EXPECT_LT(error_of[1], 0.05);
  EXPECT_LT(error_of[1], 1.5 * error_of[0] + 0.005) << "f32 " << error_of[0] << " m, bf16 " << error_of[1] << " m";
}

TEST(positioning_model, the_refresh_hook_rewrites_the_training_rows_every_epoch_and_never_sees_validation) {
  const auto train = make_toy(400, 4);
  std::vector<double> grid;
  const auto targets = bilinear_targets(train.positions, grid);
  positioning_model m({.hidden = {32, 32, 16, 16, 16}}, 64, 36, grid, 7);
  training_data data{400, 64, train.features, targets, train.positions, 2, {}};
  std::vector<int> epochs;
  std::set<std::int64_t> seen;
  data.refresh = [&](int epoch, std::span<const std::int64_t> rows, std::span<float> out) {
    epochs.push_back(epoch);
    ASSERT_EQ(out.size(), rows.size() * 64);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      seen.insert(rows[i]);
      // The clean row, as an augmentation that changes nothing would write it.
      std::copy_n(train.features.begin() + rows[i] * 64, 64, out.begin() + static_cast<std::ptrdiff_t>(i * 64));
    }
  };
  const auto report = m.train(data, {.epochs = 3, .batch_size = 32, .validation_fraction = 0.25, .patience = 0});
  EXPECT_EQ(epochs, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(seen.size(), report.num_train);
  EXPECT_EQ(report.num_validation, 100u);
  // An identity refresh trains exactly as no refresh does.
  positioning_model plain({.hidden = {32, 32, 16, 16, 16}}, 64, 36, grid, 7);
  plain.train({400, 64, train.features, targets, train.positions, 2, {}},
              {.epochs = 3, .batch_size = 32, .validation_fraction = 0.25, .patience = 0});
  std::vector<float> a(400 * 36), b(400 * 36);
  m.predict(train.features, 400, a);
  plain.predict(train.features, 400, b);
  EXPECT_EQ(a, b);
}

TEST(positioning_model, checkpoint_round_trip_gives_bit_identical_predictions) {
  const auto train = make_toy(400, 3);
  std::vector<double> grid;
  const auto targets = bilinear_targets(train.positions, grid);
  positioning_model m({.hidden = {32, 32, 16, 16, 16}}, 64, 36, grid, 7);
  m.train({400, 64, train.features, targets, train.positions, 2, {}}, {.epochs = 2, .batch_size = 32});
  const auto path = temp_path("ckpt");
  m.save(path, R"({"hello": 1})");
  std::string metadata;
  const auto loaded = positioning_model::load(path, metadata);
  EXPECT_EQ(metadata, R"({"hello": 1})");
  EXPECT_EQ(loaded.num_parameters(), m.num_parameters());
  std::vector<float> a(400 * 36), b(400 * 36);
  m.predict(train.features, 400, a);
  loaded.predict(train.features, 400, b);
  EXPECT_EQ(a, b);
  std::filesystem::remove(path);
}

TEST(dense_network, folded_form_equals_the_torch_network) {
  // Trained for a few epochs so BatchNorm's running statistics are far from (0, 1) and the fold
  // matters; odd widths exercise the kernels' tails.
  const auto train = make_toy(600, 4);
  std::vector<double> grid;
  const auto targets = bilinear_targets(train.positions, grid);
  for (auto output : {output_kind::probmap, output_kind::coords}) {
    positioning_model m({.output = output, .hidden = {37, 29, 17, 13, 11}}, 64,
                        output == output_kind::probmap ? 36 : 2, grid, 8);
    m.train({600, 64, train.features, targets, train.positions, 2, {}}, {.epochs = 3, .batch_size = 32});
    const std::size_t n = 50, k = m.num_outputs();
    const std::span<const float> x(train.features.data(), n * 64);
    std::vector<float> expected(n * k);
    m.predict(x, n, expected);
    const auto f32 = m.to_dense(weight_precision::f32);
    EXPECT_EQ(f32.num_features(), 64u);
    EXPECT_EQ(f32.num_outputs(), k);
    std::vector<float> batched(n * k), single(k);
    f32.forward(x, n, batched, 2);
    for (std::size_t i = 0; i < n * k; ++i) EXPECT_NEAR(batched[i], expected[i], 2e-5) << i;
    std::vector<float> few(3 * k);  // a batch small enough for small_batch_gemm
    f32.forward(x.first(3 * 64), 3, few, 1);
    for (std::size_t i = 0; i < 3 * k; ++i) EXPECT_NEAR(few[i], expected[i], 2e-5) << i;
    for (std::size_t s = 0; s < n; ++s) {
      f32.forward(x.subspan(s * 64, 64), 1, single, 2);
      for (std::size_t j = 0; j < k; ++j) EXPECT_NEAR(single[j], expected[s * k + j], 2e-5);
    }
    // Half-precision weights: every weight within 2^-11 relative, outputs close; the batch and
    // batch-1 paths see the same rounded weights.
    const auto f16 = m.to_dense(weight_precision::f16);
    EXPECT_EQ(f16.weight_bytes() * 2, f32.weight_bytes());
    std::vector<float> batched16(n * k);
    f16.forward(x, n, batched16, 1);
    for (std::size_t s = 0; s < n; ++s) {
      f16.forward(x.subspan(s * 64, 64), 1, single, 2);
      for (std::size_t j = 0; j < k; ++j) {
        EXPECT_NEAR(single[j], batched16[s * k + j], 2e-5);
        EXPECT_NEAR(single[j], expected[s * k + j], 2e-2 * (1 + std::abs(expected[s * k + j])));
      }
    }
  }
}

TEST(gemv_f16, equals_the_float_product_of_the_rounded_weights) {
  rng r(11);
  for (const std::size_t rows : {1u, 3u, 4u, 9u, 300u}) {
    for (const std::size_t cols : {1u, 15u, 16u, 33u, 700u}) {
      std::vector<std::uint16_t> w(rows * cols);
      std::vector<float> x(cols), b(rows), y(rows);
      for (auto& v : w) v = float_to_half_bits(static_cast<float>(r.normal()));
      for (auto& v : x) v = static_cast<float>(r.normal());
      for (auto& v : b) v = static_cast<float>(r.normal());
      gemv_f16(w, x, b, y, 2);
      for (std::size_t i = 0; i < rows; ++i) {
        double expected = b[i];
        for (std::size_t j = 0; j < cols; ++j) expected += double(half_bits_to_float(w[i * cols + j])) * x[j];
        EXPECT_NEAR(y[i], expected, 1e-5 * (1.0 + std::sqrt(double(cols))) * 4) << rows << "x" << cols;
      }
    }
  }
}

// Every batch size the kernel's blocks split into (4 rows at a time, then 3, 2, 1), odd unit
// counts (the two-row blocks' tail) and column counts around its 8-wide vectors, on 1 and 2
// threads, float and half weights: the float product of the weights it was given.
TEST(small_batch_gemm, equals_the_float_product_for_every_batch_and_shape) {
  rng r(12);
  for (const std::size_t n : {1u, 2u, 3u, 4u, 5u, 7u, 9u, 16u}) {
    for (const std::size_t rows : {1u, 3u, 8u, 301u}) {
      for (const std::size_t cols : {1u, 7u, 8u, 33u, 700u}) {
        std::vector<float> w(rows * cols), x(n * cols), y(n * rows), y16(n * rows);
        std::vector<std::uint16_t> w16(rows * cols);
        for (std::size_t i = 0; i < w.size(); ++i) w[i] = half_bits_to_float(w16[i] = float_to_half_bits(static_cast<float>(r.normal())));
        for (auto& v : x) v = static_cast<float>(r.normal());
        for (const int threads : {1, 2}) {
          std::fill(y.begin(), y.end(), std::nanf(""));  // an output unit a thread skipped stays NaN
          std::fill(y16.begin(), y16.end(), std::nanf(""));
          small_batch_gemm(w, x, n, y, threads);
          small_batch_gemm(w16, x, n, y16, threads);
          for (std::size_t b = 0; b < n; ++b) {
            for (std::size_t j = 0; j < rows; ++j) {
              double expected = 0.0;
              for (std::size_t c = 0; c < cols; ++c) expected += double(w[j * cols + c]) * x[b * cols + c];
              const double tol = 1e-5 * (1.0 + std::sqrt(double(cols))) * 4;
              EXPECT_NEAR(y[b * rows + j], expected, tol) << n << " x " << rows << " x " << cols;
              EXPECT_NEAR(y16[b * rows + j], expected, tol) << n << " x " << rows << " x " << cols;
            }
          }
        }
      }
    }
  }
}

TEST(positioning_model, bad_inputs_are_clear_errors) {
  std::vector<double> grid{0, 0, 1, 0, 0, 1};
  positioning_model m({.hidden = {4, 4, 4, 4, 4}}, 10, 3, grid, 1);
  const std::vector<float> f(5 * 9), t(5 * 3);
  const std::vector<double> p(5 * 2);
  EXPECT_THAT([&] { m.train({5, 9, f, t, p, 2, {}}, {}); },
              testing::ThrowsMessage<error>(HasSubstr("has 9 features per row, the network expects 10")));
  const auto junk = temp_path("junk");
  std::ofstream(junk) << "not a checkpoint";
  std::string metadata;
  EXPECT_THAT([&] { positioning_model::load(junk, metadata); },
              testing::ThrowsMessage<error>(HasSubstr("not a readable checkpoint")));
  std::filesystem::remove(junk);
  EXPECT_THAT([&] { positioning_model::load(temp_path("absent"), metadata); },
              testing::ThrowsMessage<error>(HasSubstr("no such file")));
  // A loss gone non-finite (here a NaN feature, as an unchecked input would bring) stops the run
  // in that epoch, before non-finite weights reach a checkpoint.
  const auto toy = make_toy(64, 9);
  std::vector<double> toy_grid;
  const auto toy_targets = bilinear_targets(toy.positions, toy_grid);
  auto broken = toy.features;
  broken[5] = std::nanf("");
  positioning_model diverging({.hidden = {8, 8, 8, 8, 8}}, 64, 36, toy_grid, 1);
  EXPECT_THAT([&] { diverging.train({64, 64, broken, toy_targets, toy.positions, 2, {}}, {.epochs = 3, .batch_size = 32}); },
              testing::ThrowsMessage<error>(HasSubstr("training diverged in epoch 1: the loss is NaN")));
  EXPECT_THAT([] { validate(training_config{.batch_size = 1}); },
              testing::ThrowsMessage<error>(HasSubstr("batch_size = 1")));
  EXPECT_THAT([] { validate(network_config{.hidden = {1, 2}}); },
              testing::ThrowsMessage<error>(HasSubstr("network_config::hidden has 2 entries; must have 5")));
  EXPECT_THAT([] { validate(network_config{.hidden = {8, 8, 0, 8, 8}}); },
              testing::ThrowsMessage<error>(HasSubstr("network_config::hidden[2] = 0; must be in [1, 65536]")));
}

}  // namespace
}  // namespace csipos::nn
