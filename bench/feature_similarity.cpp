// SPDX-License-Identifier: MIT
// The measured table of docs/features.md: median cosine similarity between the features of a
// simulated channel and of (a) the same channel with a timing offset of 0.25 ... 4 samples and
// (b) the channel at a position 1 ... 30 cm away (same heading, same instant), for every feature
// type. Clean channels (no noise, no other impairments), so the table isolates each effect.
//   feature_similarity [SCENARIO] [POSITIONS]
#include "csipos/core/rng.h"
#include "csipos/features/extractor.h"
#include "csipos/sim/channel_model.h"
#include "csipos/sim/impairments.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

using namespace csipos;

namespace {

double cosine(std::span<const float> a, std::span<const float> b) {
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += double(a[i]) * b[i];
    aa += double(a[i]) * a[i];
    bb += double(b[i]) * b[i];
  }
  return ab / std::sqrt(aa * bb);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string name = argc > 1 ? argv[1] : "lab-los";
  const std::size_t num_positions = argc > 2 ? std::stoul(argv[2]) : 300;
  const sim::scenario s = sim::preset(name);
  const sim::channel_model model(s, 1, 0, 600.0);
  const auto& n = model.numerology();
  const int mr = s.aps[0].num_rx, mt = s.ue.num_tx;
  const std::size_t row = static_cast<std::size_t>(n.num_subcarriers * mr * mt);
  const std::vector<double> offsets{0.0, 0.25, 0.5, 1.0, 2.0, 4.0};
  const std::vector<double> moves_m{0.01, 0.02, 0.05, 0.30};

  struct kind {
    std::string label;
    features::feature_config config;
  };
  const std::vector<kind> kinds{
      {"autocorr, LS (paper)", {.type = features::feature_type::autocorr}},
      {"autocorr, IFFT", {.type = features::feature_type::autocorr, .delay = features::delay_method::ifft}},
      {"autocorr-freq", {.type = features::feature_type::autocorr_freq}},
      {"beamspace (conventional)", {.type = features::feature_type::beamspace}},
  };

  fmt::print("| feature | offset 0 | 0.25 | 0.5 | 1 | 2 | 4 samples | move 1 cm | 2 cm | 5 cm | 30 cm |\n");
  fmt::print("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& k : kinds) {
    const features::feature_extractor x(k.config, n, mr, mt, 2);
    const std::size_t f = x.num_features();
    std::vector<std::vector<double>> by_offset(offsets.size()), by_move(moves_m.size());
    rng engine(derive_seed(5, 1));
    sim::ray_set scratch;
    std::vector<cf32> base(row), batch;
    std::vector<float> feats;
    std::vector<std::uint8_t> valid;
    for (std::size_t p = 0; p < num_positions; ++p) {
      const sim::pose pose{engine.uniform(s.area.x_min + 0.35, s.area.x_max - 0.35),
                           engine.uniform(s.area.y_min + 0.35, s.area.y_max - 0.35),
                           engine.uniform(-std::numbers::pi, std::numbers::pi),
                           engine.uniform(0.0, 600.0)};
      const double direction = engine.uniform(0.0, 2 * std::numbers::pi);
      model.clean_csi(0, pose, base, scratch);
      // Row 0: the channel; then one row per offset and one per displacement.
      batch.clear();
      batch.insert(batch.end(), base.begin(), base.end());
      for (double o : offsets) {
        std::vector<cf32> h = base;
        sim::apply_delay(h, n.num_subcarriers, mr * mt, o);
        batch.insert(batch.end(), h.begin(), h.end());
      }
      for (double d : moves_m) {
        sim::pose q = pose;
        q.x_m += d * std::cos(direction);
        q.y_m += d * std::sin(direction);
        std::vector<cf32> h(row);
        model.clean_csi(0, q, h, scratch);
        batch.insert(batch.end(), h.begin(), h.end());
      }
      const std::size_t rows = 1 + offsets.size() + moves_m.size();
      feats.assign(rows * f, 0.0f);
      valid.assign(rows, 0);
      x.extract(batch, rows, feats, valid);
      const std::span<const float> ref(feats.data(), f);
      for (std::size_t i = 0; i < offsets.size(); ++i) {
        by_offset[i].push_back(cosine(ref, std::span<const float>(feats).subspan((1 + i) * f, f)));
      }
      for (std::size_t i = 0; i < moves_m.size(); ++i) {
        by_move[i].push_back(cosine(ref, std::span<const float>(feats).subspan((1 + offsets.size() + i) * f, f)));
      }
    }
    fmt::print("| {} |", k.label);
    for (auto& v : by_offset) fmt::print(" {:.4f} |", median(v));
    for (auto& v : by_move) fmt::print(" {:.4f} |", median(v));
    fmt::print("\n");
  }
  fmt::print("\nscenario {}, AP 0, {} random positions, medians; clean channel (no noise)\n", name,
             num_positions);
  return 0;
}
