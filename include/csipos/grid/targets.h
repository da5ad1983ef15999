// SPDX-License-Identifier: MIT
// Minimum-variance probability maps, Eq. (minvarianceprobabilitymap):
//   minimise sum_k p_k |g_k - x|^2  s.t.  |G p - x| <= eps,  sum p = 1,  p >= 0.
// eps = 0: on a regular grid the corners of x's cell with multilinear weights (any weights that
// reproduce x on the cell are optimal; multilinear is the canonical choice); on an irregular grid
// the barycentric coordinates of x in its Delaunay simplex (lifting-map argument, docs/training.md).
// eps > 0: with y = G p the objective is L(y) - 2 x^T y + |x|^2, L the lower convex envelope of the
// lifted points (g_k, |g_k|^2) - linear on each Delaunay simplex - minimised exactly over the
// eps-ball by checking the extreme points of every (simplex, ball) intersection.
#pragma once

#include "csipos/grid/grid.h"

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace csipos::grid {

/// What happens to a position outside the grid's convex hull (where no PMF reproduces it).
enum class outside_policy {
  /// Use the nearest point of the hull instead, and count it (default).
  project,
  /// Produce no target, and count it; the caller drops the sample.
  reject,
};

std::string to_string(outside_policy policy);
outside_policy outside_policy_from_string(const std::string& name);
inline void parse(const std::string& name, outside_policy& out) { out = outside_policy_from_string(name); }

struct target_config {
  /// Allowed distance between G p and x [m], >= 0.
  double epsilon_m = 0.0;
  outside_policy outside = outside_policy::project;

  bool operator==(const target_config&) const = default;
};

/// The field list of target_config (core/fields.h).
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, target_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("epsilon_m", c.epsilon_m, {.flag = "--epsilon", .help = "target tolerance |G p - x| <= eps [m]", .min = 0});
  v.field("outside", c.outside, {.flag = "--outside", .help = "positions outside the grid's hull: project or reject"});
}

/// A target PMF: at most 8 non-zero weights (D + 1 for simplices, 2^D for regular cells).
struct sparse_pmf {
  std::array<std::uint32_t, 8> index{};
  std::array<double, 8> weight{};
  int count = 0;
};

enum class target_status { inside, projected, rejected };

/// Counts of a batch.
struct target_counts {
  std::size_t inside = 0, projected = 0, rejected = 0;
};

/// Builds targets for one grid; construction triangulates irregular grids (and any grid when
/// eps > 0) once. target() is const and thread-safe.
class target_builder {
 public:
  target_builder(const grid& g, const target_config& config);
  ~target_builder();
  target_builder(target_builder&&) noexcept;

  const grid& points() const;
  const target_config& config() const;

  /// The target for position x [D]; `out` is valid unless the status is rejected.
  target_status target(std::span<const double> x, sparse_pmf& out) const;

  /// Dense targets for positions [N, D] into pmfs [N, K]; rejected rows are all zero and
  /// flagged 0 in `kept` [N].
  target_counts targets(std::span<const double> positions, std::span<float> pmfs,
                        std::span<std::uint8_t> kept) const;

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
};

/// Variance sum_k p_k |g_k - x|^2 of a sparse PMF about x (the objective).
double variance_about(const grid& g, const sparse_pmf& p, std::span<const double> x);

}  // namespace csipos::grid
