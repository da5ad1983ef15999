// SPDX-License-Identifier: MIT
#include "csipos/core/fnv1a.h"
#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/partial_files.h"
#include "csipos/core/rng.h"
#include "csipos/nn/dense_network.h"
#include "torch_support_impl.h"

#include <ATen/autocast_mode.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>
#include <system_error>

namespace csipos::nn {

struct positioning_model::impl {
  network_config config;
  std::int64_t num_features = 0, num_outputs = 0;
  torch::Tensor grid;  // [K, D] float32, probmap only
  std::shared_ptr<detail::network> net;

  // Positions estimated from raw network outputs: x_hat = softmax(z) G (probmap) or z (coords).
  torch::Tensor positions_from(const torch::Tensor& out) const {
    return config.output == output_kind::probmap ? torch::softmax(out, 1).matmul(grid) : out;
  }
};

namespace {

constexpr std::int64_t checkpoint_version = 1;

torch::Tensor as_tensor(std::span<const float> v, std::int64_t rows, std::int64_t cols) {
  // from_blob does not copy: callers keep the span alive while the tensor is used.
  return torch::from_blob(const_cast<float*>(v.data()), {rows, cols}, torch::kFloat32);
}

// A training forward pass in `precision`. bf16 is LibTorch's CPU autocast: the linear layers
// multiply bfloat16 copies of their inputs and weights (oneDNN, float accumulation) and return
// bfloat16, so the activations between them are bfloat16; the weights stay float, and the
// output comes back as float for the loss. The cast weights are cached
// only within the pass: Adam changes the weights in place after it.
torch::Tensor forward_in(training_precision precision, detail::network& net, const torch::Tensor& x) {
  if (precision != training_precision::bf16) return net.forward(x);
  struct autocast_scope {
    bool was_enabled = at::autocast::is_cpu_enabled();
    at::ScalarType was_dtype = at::autocast::get_autocast_cpu_dtype();
    autocast_scope() {
      at::autocast::set_cpu_enabled(true);
      at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
    }
    ~autocast_scope() {
      at::autocast::set_cpu_enabled(was_enabled);
      at::autocast::set_autocast_cpu_dtype(was_dtype);
      at::autocast::clear_cache();
    }
  } scope;
  return net.forward(x).to(torch::kFloat32);
}

}  // namespace

positioning_model::positioning_model(std::unique_ptr<impl> state) : impl_(std::move(state)) {}

positioning_model::positioning_model(const network_config& config, std::size_t num_features,
                                     std::size_t num_outputs, std::span<const double> grid_points,
                                     std::uint64_t seed)
    : impl_(std::make_unique<impl>()) {
  validate(config);
  CSIPOS_CHECK(num_features > 0 && num_outputs > 0);
  auto& s = *impl_;
  s.config = config;
  s.num_features = static_cast<std::int64_t>(num_features);
  s.num_outputs = static_cast<std::int64_t>(num_outputs);
  if (config.output == output_kind::probmap) {
    CSIPOS_CHECK(grid_points.size() % num_outputs == 0 && !grid_points.empty(),
                 "a probmap model needs the K x D grid");
    const auto d = static_cast<std::int64_t>(grid_points.size() / num_outputs);
    s.grid = torch::from_blob(const_cast<double*>(grid_points.data()), {s.num_outputs, d}, torch::kFloat64)
                 .to(torch::kFloat32).clone();
  }
  torch::manual_seed(seed);
  s.net = std::make_shared<detail::network>(config, s.num_features, s.num_outputs);
  detail::glorot_initialise(*s.net);
}

positioning_model::~positioning_model() = default;
positioning_model::positioning_model(positioning_model&&) noexcept = default;
positioning_model& positioning_model::operator=(positioning_model&&) noexcept = default;

const network_config& positioning_model::config() const { return impl_->config; }
std::size_t positioning_model::num_features() const { return static_cast<std::size_t>(impl_->num_features); }
std::size_t positioning_model::num_outputs() const { return static_cast<std::size_t>(impl_->num_outputs); }

std::size_t positioning_model::num_parameters() const {
  std::size_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += static_cast<std::size_t>(p.numel());
  return n;
}

training_report positioning_model::train(const training_data& data, const training_config& config,
                                         const std::function<void(const epoch_report&)>& progress) {
  validate(config);
  auto& s = *impl_;
  const auto start = std::chrono::steady_clock::now();
  const auto n = static_cast<std::int64_t>(data.num_samples);
  if (static_cast<std::int64_t>(data.num_features) != s.num_features) {
    raise("training data has {} features per row, the network expects {}", data.num_features, s.num_features);
  }
  CSIPOS_CHECK_EQ(data.features.size(), data.num_samples * data.num_features);
  CSIPOS_CHECK_EQ(data.positions.size(), data.num_samples * static_cast<std::size_t>(data.num_dims));
  torch::set_num_threads(config.threads);
  torch::manual_seed(config.seed);

  // Validation split from the training rows: a seeded random subset.
  std::vector<std::int64_t> order(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  rng split_engine(derive_seed(config.seed, 1));
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[split_engine.uniform_index(i)]);
  const auto num_val = static_cast<std::int64_t>(std::llround(config.validation_fraction * static_cast<double>(n)));
  const auto num_train = n - num_val;
  if (num_train < 2) {  // batches of one are refused (BatchNorm needs two): no batch size helps
    raise("only {} training row{}{}; training needs at least 2", num_train, num_train == 1 ? "" : "s",
          num_val > 0 ? fmt::format(" after holding {} out for validation", num_val) : std::string());
  }
  if (num_train < config.batch_size) {
    // A small survey (a few reference points) meets this first: say what to change.
    raise("only {} training rows{}; need at least the batch size {}: a smaller batch (csipos train --batch {}) trains on them",
          num_train, num_val > 0 ? fmt::format(" after holding {} out for validation", num_val) : std::string(),
          config.batch_size, std::max<std::int64_t>(2, num_train / 4));
  }
  const auto all_x = as_tensor(data.features, n, s.num_features);
  const auto all_pos = torch::from_blob(const_cast<double*>(data.positions.data()), {n, data.num_dims},
                                        torch::kFloat64).to(torch::kFloat32);
  torch::Tensor all_y;
  if (s.config.output == output_kind::probmap) {
    CSIPOS_CHECK_EQ(data.targets.size(), data.num_samples * static_cast<std::size_t>(s.num_outputs));
    all_y = as_tensor(data.targets, n, s.num_outputs);
  } else {
    CSIPOS_CHECK_EQ(static_cast<std::int64_t>(data.num_dims), s.num_outputs);
    all_y = all_pos;
  }
  const auto index = torch::tensor(order, torch::kInt64);
  const auto train_index = index.slice(0, 0, num_train);
  const auto val_index = index.slice(0, num_train, n);
  // Contiguous copies: index_select per batch on a contiguous block is the cheapest gather.
  auto train_x = all_x.index_select(0, train_index);
  std::vector<float> fresh;
  if (data.refresh) fresh.resize(static_cast<std::size_t>(num_train) * data.num_features);
  const auto train_y = all_y.index_select(0, train_index);
  const auto val_x = all_x.index_select(0, val_index);
  const auto val_pos = all_pos.index_select(0, val_index);

  torch::optim::AdamW optimizer(s.net->parameters(),
                                torch::optim::AdamWOptions(config.learning_rate).weight_decay(config.weight_decay));
  const std::int64_t steps_per_epoch = num_train / config.batch_size;  // drop the ragged batch
  const double total_steps = static_cast<double>(steps_per_epoch) * config.epochs;
  const double lr_min = config.learning_rate * config.final_lr_fraction;

  const auto precision = resolve(config.precision);
  training_report report;
  report.precision = precision;
  report.num_train = static_cast<std::size_t>(num_train);
  report.num_validation = static_cast<std::size_t>(num_val);
  report.best_validation_mean_m = std::numeric_limits<double>::infinity();
  std::vector<torch::Tensor> best_state;
  auto snapshot = [&] {
    best_state.clear();
    for (const auto& p : s.net->parameters()) best_state.push_back(p.detach().clone());
    for (const auto& b : s.net->buffers()) best_state.push_back(b.detach().clone());
  };
  int since_best = 0;
  rng shuffle_engine(derive_seed(config.seed, 2));
  std::vector<std::int64_t> perm(static_cast<std::size_t>(num_train));
  std::int64_t step = 0;
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    const auto epoch_start = std::chrono::steady_clock::now();
    for (std::int64_t i = 0; i < num_train; ++i) perm[static_cast<std::size_t>(i)] = i;
    for (std::size_t i = perm.size(); i > 1; --i) std::swap(perm[i - 1], perm[shuffle_engine.uniform_index(i)]);
    const auto perm_tensor = torch::tensor(perm, torch::kInt64);
    if (data.refresh) {
      data.refresh(epoch, std::span<const std::int64_t>(order.data(), static_cast<std::size_t>(num_train)), fresh);
      train_x.copy_(as_tensor(fresh, num_train, s.num_features));
    }
    s.net->train();
    double loss_sum = 0.0;
    double lr = config.learning_rate;
    for (std::int64_t b = 0; b < steps_per_epoch; ++b, ++step) {
      lr = lr_min + 0.5 * (config.learning_rate - lr_min) *
                        (1.0 + std::cos(std::numbers::pi * static_cast<double>(step) / total_steps));
      for (auto& group : optimizer.param_groups()) {
        static_cast<torch::optim::AdamWOptions&>(group.options()).lr(lr);
      }
      const auto idx = perm_tensor.slice(0, b * config.batch_size, (b + 1) * config.batch_size);
      const auto x = train_x.index_select(0, idx);
      const auto y = train_y.index_select(0, idx);
      optimizer.zero_grad();
      const auto out = forward_in(precision, *s.net, x);
      const auto loss = s.config.output == output_kind::probmap ? detail::bce_softmax_loss(out, y)
                                                                : torch::mse_loss(out, y);
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>();
    }
    epoch_report e;
    e.epoch = epoch;
    e.train_loss = loss_sum / static_cast<double>(std::max<std::int64_t>(1, steps_per_epoch));
    e.learning_rate = lr;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    e.samples_per_s = static_cast<double>(steps_per_epoch * config.batch_size) / seconds;
    if (num_val > 0) {
      torch::NoGradGuard no_grad;
      s.net->eval();
      const auto est = s.positions_from(s.net->forward(val_x));
      e.validation_mean_m = (est - val_pos).norm(2, 1).mean().item<double>();
    } else {
      e.validation_mean_m = std::nan("");
    }
    report.epochs.push_back(e);
    if (progress) progress(e);
    // A loss gone to NaN or Inf has taken the weights with it: no later epoch recovers, and the
    // checkpoint would hold non-finite values.
    if (!std::isfinite(e.train_loss)) {
      raise("training diverged in epoch {}: the loss is {}; lower training_config::learning_rate (now {:g})", epoch,
            std::isnan(e.train_loss) ? "NaN" : "infinite", config.learning_rate);
    }
    const bool better = num_val == 0 || e.validation_mean_m < report.best_validation_mean_m;
    if (better) {
      report.best_validation_mean_m = num_val == 0 ? e.validation_mean_m : e.validation_mean_m;
      report.best_epoch = epoch;
      snapshot();
      since_best = 0;
    } else if (config.patience > 0 && ++since_best >= config.patience) {
      break;
    }
  }
  // Keep the best epoch's weights and BatchNorm statistics.
  {
    torch::NoGradGuard no_grad;
    std::size_t i = 0;
    for (auto& p : s.net->parameters()) p.copy_(best_state[i++]);
    for (auto& b : s.net->buffers()) b.copy_(best_state[i++]);
  }
  s.net->eval();
  report.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

void positioning_model::predict(std::span<const float> features, std::size_t n,
                                std::span<float> outputs) const {
  const auto& s = *impl_;
  CSIPOS_CHECK_EQ(features.size(), n * static_cast<std::size_t>(s.num_features));
  CSIPOS_CHECK_EQ(outputs.size(), n * static_cast<std::size_t>(s.num_outputs));
  if (n == 0) return;
  torch::NoGradGuard no_grad;
  s.net->eval();
  auto out = s.net->forward(as_tensor(features, static_cast<std::int64_t>(n), s.num_features));
  if (s.config.output == output_kind::probmap) out = torch::softmax(out, 1);
  out = out.contiguous();
  std::copy_n(out.data_ptr<float>(), outputs.size(), outputs.data());
}

dense_network positioning_model::to_dense(weight_precision precision) const {
  return dense_network(folded_layers(), impl_->config.output, precision);
}

std::vector<dense_layer> positioning_model::folded_layers() const {
  const auto& s = *impl_;
  torch::NoGradGuard no_grad;
  const auto to_vector = [](const torch::Tensor& t) {
    const auto c = t.to(torch::kFloat32).contiguous();
    return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  };
  std::vector<dense_layer> layers;
  const torch::nn::Linear* linears[] = {&s.net->l1, &s.net->l2, &s.net->l3, &s.net->l4, &s.net->l5, &s.net->l6};
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& lin = *linears[i];
    auto w = lin->weight.to(torch::kFloat64);
    auto b = lin->bias.to(torch::kFloat64);
    if (i < 2) {
      // Evaluation-mode BatchNorm is gamma (z - mean) / sqrt(var + eps) + beta: fold it into
      // the linear layer before it (in double, rounded once).
      const auto& bn = i == 0 ? s.net->bn1 : s.net->bn2;
      const auto scale = bn->weight.to(torch::kFloat64) /
                         torch::sqrt(bn->running_var.to(torch::kFloat64) + bn->options.eps());
      w = w * scale.unsqueeze(1);
      b = (b - bn->running_mean.to(torch::kFloat64)) * scale + bn->bias.to(torch::kFloat64);
    }
    dense_layer l;
    l.out = static_cast<std::size_t>(w.size(0));
    l.in = static_cast<std::size_t>(w.size(1));
    l.weight = to_vector(w);
    l.bias = to_vector(b);
    l.relu = i < 5;
    layers.push_back(std::move(l));
  }
  return layers;
}

namespace {

// FNV-1a over every parameter's and buffer's bytes, in the module's own order: a damaged
// archive whose tensors still parse is caught on load. Checkpoints store it as
// csipos_weights_fnv1a64; older ones stored csipos_weights_fnv1a, computed from the legacy
// offset basis (core/fnv1a.h), and are verified with that.
std::int64_t weights_checksum(const torch::nn::Module& net, std::uint64_t offset_basis = fnv1a_offset) {
  std::uint64_t hash = offset_basis;
  const auto add = [&hash](const torch::Tensor& t) {
    const auto c = t.detach().contiguous().to(torch::kCPU);
    const auto n = static_cast<std::size_t>(c.numel()) * c.element_size();
    hash = fnv1a(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(c.data_ptr()), n), hash);
  };
  for (const auto& p : net.named_parameters()) add(p.value());
  for (const auto& b : net.named_buffers()) add(b.value());
  return static_cast<std::int64_t>(hash);
}

// The first parameter or buffer with a NaN or an infinity, or an empty string.
std::string first_non_finite(const torch::nn::Module& net) {
  for (const auto& p : net.named_parameters()) {
    if (!torch::isfinite(p.value()).all().item<bool>()) return p.key();
  }
  for (const auto& b : net.named_buffers()) {
    if (b.value().is_floating_point() && !torch::isfinite(b.value()).all().item<bool>()) return b.key();
  }
  return {};
}

}  // namespace

namespace {

// The archive's records: architecture, grid, metadata, weights and their checksum.
void write_archive(const positioning_model::impl& s, const std::string& metadata, torch::serialize::OutputArchive& archive) {
  s.net->save(archive);
  std::vector<std::int64_t> arch{checkpoint_version, s.num_features, s.num_outputs, s.config.output == output_kind::probmap ? 0 : 1};
  arch.insert(arch.end(), s.config.hidden.begin(), s.config.hidden.end());
  archive.write("csipos_architecture", torch::tensor(arch, torch::kInt64));
  if (s.grid.defined()) archive.write("csipos_grid", s.grid);
  std::vector<std::int64_t> bytes(metadata.begin(), metadata.end());
  archive.write("csipos_metadata", torch::tensor(bytes, torch::kInt64).to(torch::kUInt8));
  archive.write("csipos_weights_fnv1a64", torch::tensor({weights_checksum(*s.net)}, torch::kInt64));
}

// The network of an archive loaded from `name`, checked.
std::unique_ptr<positioning_model::impl> read_archive(torch::serialize::InputArchive& archive, const std::string& name,
                                                      std::string& metadata) {
  auto state = std::make_unique<positioning_model::impl>();
  torch::Tensor arch;
  if (!archive.try_read("csipos_architecture", arch)) raise("cannot read '{}': not a csipos checkpoint (no architecture record)", name);
  arch = arch.contiguous();
  const auto* a = arch.data_ptr<std::int64_t>();
  if (arch.numel() != 9 || a[0] != checkpoint_version) raise("cannot read '{}': unsupported checkpoint version", name);
  state->num_features = a[1];
  state->num_outputs = a[2];
  state->config.output = a[3] == 0 ? output_kind::probmap : output_kind::coords;
  state->config.hidden.assign(a + 4, a + 9);
  validate(state->config);
  if (state->config.output == output_kind::probmap) {
    if (!archive.try_read("csipos_grid", state->grid)) raise("cannot read '{}': probmap checkpoint without its grid", name);
  }
  torch::Tensor bytes;
  if (archive.try_read("csipos_metadata", bytes)) {
    bytes = bytes.contiguous();
    metadata.assign(reinterpret_cast<const char*>(bytes.data_ptr<std::uint8_t>()), static_cast<std::size_t>(bytes.numel()));
  }
  state->net = std::make_shared<detail::network>(state->config, state->num_features, state->num_outputs);
  state->net->load(archive);
  state->net->eval();
  if (const auto bad = first_non_finite(*state->net); !bad.empty()) {
    raise("cannot read '{}': the weights of {} are not finite (NaN or Inf); the checkpoint is damaged", name, bad);
  }
  torch::Tensor checksum;  // checkpoints before the checksum have none
  std::optional<std::int64_t> expected, recorded;
  if (archive.try_read("csipos_weights_fnv1a64", checksum)) {
    recorded = checksum.item<std::int64_t>(), expected = weights_checksum(*state->net);
  } else if (archive.try_read("csipos_weights_fnv1a", checksum)) {
    recorded = checksum.item<std::int64_t>(), expected = weights_checksum(*state->net, fnv1a_legacy_offset);
  }
  if (recorded != expected) raise("cannot read '{}': the weights do not match their checksum; the checkpoint is damaged", name);
  return state;
}

}  // namespace

void positioning_model::save(const std::filesystem::path& path, const std::string& metadata) const {
  std::filesystem::path partial = path;
  partial += ".partial";
  const partial_registration removed_on_signal(partial);
  try {
    torch::serialize::OutputArchive archive;
    write_archive(*impl_, metadata, archive);
    archive.save_to(partial.string());
  } catch (const c10::Error& e) {
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    raise("cannot write '{}': {}", path.string(), e.what_without_backtrace());
  }
  rename_into_place(partial, path);
}

std::vector<std::uint8_t> positioning_model::archive_bytes(const std::string& metadata) const {
  std::ostringstream out;
  try {
    torch::serialize::OutputArchive archive;
    write_archive(*impl_, metadata, archive);
    archive.save_to(out);
  } catch (const c10::Error& e) {
    raise("cannot serialise the network: {}", e.what_without_backtrace());
  }
  const auto text = std::move(out).str();
  return {text.begin(), text.end()};
}

namespace {

// The first line of LibTorch's message, at most 200 characters: a TorchScript parser error is a
// multi-line dump with the source it choked on.
std::string first_line_of(const std::string& text) {
  auto line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == ':' || line.back() == ' ' || line.back() == '\'' || line.back() == '\r')) line.pop_back();
  return line.substr(0, 200);
}

}  // namespace

positioning_model positioning_model::load(const std::filesystem::path& path, std::string& metadata) {
  if (!std::filesystem::exists(path)) raise("cannot read '{}': no such file", path.string());
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path.string());
    return positioning_model(read_archive(archive, path.string(), metadata));
  } catch (const c10::Error& e) {
    raise("cannot read '{}': not a readable checkpoint ({})", path.string(), first_line_of(e.what_without_backtrace()));
  } catch (const error&) {
    throw;
  } catch (const std::exception& e) {
    raise("cannot read '{}': not a readable checkpoint (its TorchScript code: {})", path.string(), first_line_of(e.what()));
  }
}


positioning_model positioning_model::from_archive(std::span<const std::uint8_t> bytes, const std::string& name, std::string& metadata) {
  try {
    std::istringstream in(std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    torch::serialize::InputArchive archive;
    archive.load_from(in);
    return positioning_model(read_archive(archive, name, metadata));
  } catch (const c10::Error& e) {
    raise("cannot read '{}': its LibTorch archive is not readable ({})", name, first_line_of(e.what_without_backtrace()));
  } catch (const error&) {
    throw;
  } catch (const std::exception& e) {  // TorchScript's parser reports its own exception type
    raise("cannot read '{}': its LibTorch archive is not readable (its TorchScript code: {})", name, first_line_of(e.what()));
  }
}

}  // namespace csipos::nn
