// SPDX-License-Identifier: MIT
#include "csipos/grid/targets.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/vec3.h"

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace csipos::grid {
namespace {

using kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using vertex_2 = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, kernel>;
using delaunay_2 = CGAL::Delaunay_triangulation_2<kernel, CGAL::Triangulation_data_structure_2<vertex_2>>;
using vertex_3 = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, kernel>;
using delaunay_3 = CGAL::Delaunay_triangulation_3<
    kernel, CGAL::Triangulation_data_structure_3<vertex_3, CGAL::Delaunay_triangulation_cell_base_3<kernel>>>;

// Barycentric tolerance: a point this far outside a simplex (relative) still counts as inside
// (rounding on shared edges); weights are then clipped to >= 0 and renormalised.
constexpr double inside_tolerance = 1e-10;

using vec = vec3;

vec load(std::span<const double> p, int d) { return {p[0], p[1], d == 3 ? p[2] : 0.0}; }

// Barycentric coordinates of y in the simplex with vertices v[0..d] (d = 2: triangle in the
// plane z = 0; d = 3: tetrahedron). Empty when the simplex is degenerate.
std::optional<std::array<double, 4>> barycentric(const std::array<vec, 4>& v, int d, const vec& y) {
  std::array<double, 4> l{};
  if (d == 2) {
    const vec e1 = (v[1] - v[0]), e2 = (v[2] - v[0]), r = (y - v[0]);
    const double det = e1[0] * e2[1] - e1[1] * e2[0];
    if (det == 0.0) return std::nullopt;
    l[1] = (r[0] * e2[1] - r[1] * e2[0]) / det;
    l[2] = (e1[0] * r[1] - e1[1] * r[0]) / det;
    l[0] = 1.0 - l[1] - l[2];
  } else {
    const vec e1 = (v[1] - v[0]), e2 = (v[2] - v[0]), e3 = (v[3] - v[0]), r = (y - v[0]);
    const double det = dot(e1, cross(e2, e3));
    if (det == 0.0) return std::nullopt;
    l[1] = dot(r, cross(e2, e3)) / det;
    l[2] = dot(e1, cross(r, e3)) / det;
    l[3] = dot(e1, cross(e2, r)) / det;
    l[0] = 1.0 - l[1] - l[2] - l[3];
  }
  return l;
}

// Closest point to p on segment [a, b].
vec closest_on_segment(const vec& p, const vec& a, const vec& b) {
  const vec ab = (b - a);
  const double len2 = dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(dot((p - a), ab) / len2, 0.0, 1.0) : 0.0;
  return a + ab * t;
}

// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
vec closest_on_triangle(const vec& p, const vec& a, const vec& b, const vec& c) {
  const vec ab = (b - a), ac = (c - a), ap = (p - a);
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const vec bp = (p - b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const vec cp = (p - c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Clips tiny negative weights (rounding) and renormalises.
void tidy(sparse_pmf& p) {
  double sum = 0.0;
  for (int i = 0; i < p.count; ++i) {
    p.weight[i] = std::max(p.weight[i], 0.0);
    sum += p.weight[i];
  }
  for (int i = 0; i < p.count; ++i) p.weight[i] /= sum;
}

}  // namespace

std::string to_string(outside_policy policy) {
  return policy == outside_policy::project ? "project" : "reject";
}

outside_policy outside_policy_from_string(const std::string& name) {
  if (name == "project") return outside_policy::project;
  if (name == "reject") return outside_policy::reject;
  raise("unknown outside-hull policy '{}'; must be project or reject", name);
}

struct target_builder::impl {
  grid g;
  target_config config;
  int d = 2;
  // Delaunay simplices (D + 1 vertex indices) and convex-hull facets (D indices).
  std::vector<std::array<std::uint32_t, 4>> simplices;
  std::vector<std::array<std::uint32_t, 3>> hull;
  std::optional<delaunay_2> dt2;
  std::optional<delaunay_3> dt3;

  vec vertex(std::uint32_t k) const { return load(g.point(k), d); }
  double lifted(std::uint32_t k) const { const vec v = vertex(k); return dot(v, v); }

  void triangulate();
  bool locate(const vec& x, sparse_pmf& out) const;
  vec project_to_hull(const vec& x, sparse_pmf& on_facet) const;
  void multilinear(const vec& x, sparse_pmf& out) const;
  void minimise_in_ball(const vec& x, sparse_pmf& out) const;
};

void target_builder::impl::triangulate() {
  const std::size_t k = g.size();
  if (d == 2) {
    std::vector<std::pair<kernel::Point_2, std::uint32_t>> pts;
    for (std::size_t i = 0; i < k; ++i) pts.emplace_back(kernel::Point_2(g.point(i)[0], g.point(i)[1]), i);
    dt2.emplace(pts.begin(), pts.end());
    for (auto f = dt2->finite_faces_begin(); f != dt2->finite_faces_end(); ++f) {
      simplices.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info(), 0});
    }
    for (auto e = dt2->finite_edges_begin(); e != dt2->finite_edges_end(); ++e) {
      const auto face = e->first;
      const auto twin = face->neighbor(e->second);
      if (dt2->is_infinite(face) || dt2->is_infinite(twin)) {
        hull.push_back({face->vertex(delaunay_2::cw(e->second))->info(),
                        face->vertex(delaunay_2::ccw(e->second))->info(), 0});
      }
    }
  } else {
    std::vector<std::pair<kernel::Point_3, std::uint32_t>> pts;
    for (std::size_t i = 0; i < k; ++i) {
      pts.emplace_back(kernel::Point_3(g.point(i)[0], g.point(i)[1], g.point(i)[2]), i);
    }
    dt3.emplace(pts.begin(), pts.end());
    for (auto c = dt3->finite_cells_begin(); c != dt3->finite_cells_end(); ++c) {
      simplices.push_back({c->vertex(0)->info(), c->vertex(1)->info(), c->vertex(2)->info(), c->vertex(3)->info()});
    }
    for (auto c = dt3->all_cells_begin(); c != dt3->all_cells_end(); ++c) {
      if (!dt3->is_infinite(c)) continue;
      const int inf = c->index(dt3->infinite_vertex());
      std::array<std::uint32_t, 3> facet{};
      int n = 0;
      for (int i = 0; i < 4; ++i) {
        if (i != inf) facet[n++] = c->vertex(i)->info();
      }
      hull.push_back(facet);
    }
  }
  if (simplices.empty()) raise("grid points are degenerate: no Delaunay simplex");
}

bool target_builder::impl::locate(const vec& x, sparse_pmf& out) const {
  std::array<std::uint32_t, 4> idx{};
  if (d == 2) {
    delaunay_2::Locate_type lt;
    int li;
    const auto face = dt2->locate(kernel::Point_2(x[0], x[1]), lt, li);
    if (lt == delaunay_2::OUTSIDE_CONVEX_HULL || lt == delaunay_2::OUTSIDE_AFFINE_HULL) return false;
    if (lt == delaunay_2::VERTEX) {
      out.count = 1;
      out.index[0] = face->vertex(li)->info();
      out.weight[0] = 1.0;
      return true;
    }
    for (int i = 0; i < 3; ++i) idx[i] = face->vertex(i)->info();
  } else {
    delaunay_3::Locate_type lt;
    int li, lj;
    const auto cell = dt3->locate(kernel::Point_3(x[0], x[1], x[2]), lt, li, lj);
    if (lt == delaunay_3::OUTSIDE_CONVEX_HULL || lt == delaunay_3::OUTSIDE_AFFINE_HULL) return false;
    for (int i = 0; i < 4; ++i) idx[i] = cell->vertex(i)->info();
  }
  std::array<vec, 4> v{};
  for (int i = 0; i <= d; ++i) v[i] = vertex(idx[i]);
  const auto l = barycentric(v, d, x);
  if (!l) return false;
  out.count = d + 1;
  for (int i = 0; i <= d; ++i) {
    out.index[i] = idx[i];
    out.weight[i] = (*l)[i];
  }
  tidy(out);
  return true;
}

vec target_builder::impl::project_to_hull(const vec& x, sparse_pmf& on_facet) const {
  double best = std::numeric_limits<double>::infinity();
  vec best_point{};
  for (const auto& f : hull) {
    const vec q = d == 2 ? closest_on_segment(x, vertex(f[0]), vertex(f[1]))
                         : closest_on_triangle(x, vertex(f[0]), vertex(f[1]), vertex(f[2]));
    const vec diff = (q - x);
    const double dist = dot(diff, diff);
    if (dist < best) {
      best = dist;
      best_point = q;
      // Weights of q on the facet (the lower envelope there is the facet's own interpolation).
      on_facet.count = d;
      if (d == 2) {
        const vec a = vertex(f[0]), ab = (vertex(f[1]) - a);
        const double len2 = dot(ab, ab);
        const double t = len2 > 0 ? std::clamp(dot((q - a), ab) / len2, 0.0, 1.0) : 0.0;
        on_facet.index = {f[0], f[1]};
        on_facet.weight = {1.0 - t, t};
      } else {
        const vec a = vertex(f[0]);
        const vec v0 = (vertex(f[1]) - a), v1 = (vertex(f[2]) - a), v2 = (q - a);
        const double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1);
        const double d20 = dot(v2, v0), d21 = dot(v2, v1);
        const double denom = d00 * d11 - d01 * d01;
        const double wb = denom > 0 ? (d11 * d20 - d01 * d21) / denom : 0.0;
        const double wc = denom > 0 ? (d00 * d21 - d01 * d20) / denom : 0.0;
        on_facet.index = {f[0], f[1], f[2]};
        on_facet.weight = {1.0 - wb - wc, wb, wc};
      }
      tidy(on_facet);
    }
  }
  return best_point;
}

void target_builder::impl::multilinear(const vec& x, sparse_pmf& out) const {
  // Cell of x per axis (clamped into the grid) and the fraction along it.
  std::array<int, 3> cell{};
  std::array<double, 3> frac{};
  for (int a = 0; a < d; ++a) {
    const double u = (x[a] - g.origin_m[a]) / g.spacing_m[a];
    const int c = std::clamp(static_cast<int>(std::floor(u)), 0, g.shape[a] - 2);
    cell[a] = c;
    frac[a] = std::clamp(u - c, 0.0, 1.0);
  }
  out.count = 0;
  for (int corner = 0; corner < (1 << d); ++corner) {
    double w = 1.0;
    std::size_t index = 0;
    for (int a = 0; a < d; ++a) {
      const int bit = (corner >> (d - 1 - a)) & 1;
      w *= bit ? frac[a] : 1.0 - frac[a];
      index = index * static_cast<std::size_t>(g.shape[a]) + static_cast<std::size_t>(cell[a] + bit);
    }
    if (w == 0.0) continue;
    out.index[out.count] = static_cast<std::uint32_t>(index);
    out.weight[out.count] = w;
    ++out.count;
  }
}

// eps > 0: minimise phi(y) = L(y) - 2 x^T y over |y - x| <= eps. phi is linear on every simplex
// (phi = c^T y + const), so its minimum over (simplex ∩ ball) is at an extreme point of that
// convex set: a simplex vertex inside the ball, a point where an edge meets the sphere, the
// tangent point x - eps c/|c| if it lies in the simplex, or (D = 3) the tangent point on the
// circle where a face's plane cuts the sphere, if it lies in the face. x itself (feasible when
// it is in the hull) is a candidate too. The best candidate over all simplices is the optimum.
void target_builder::impl::minimise_in_ball(const vec& x, sparse_pmf& out) const {
  const double eps = config.epsilon_m;
  double best = std::numeric_limits<double>::infinity();
  std::array<vec, 4> v{};
  std::array<double, 4> lift{};
  std::vector<vec> candidates;
  for (const auto& s : simplices) {
    // Quick reject: the ball misses the simplex's bounding box.
    bool far = false;
    for (int a = 0; a < d && !far; ++a) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int i = 0; i <= d; ++i) {
        lo = std::min(lo, g.point(s[i])[a]);
        hi = std::max(hi, g.point(s[i])[a]);
      }
      far = x[a] < lo - eps || x[a] > hi + eps;
    }
    if (far) continue;
    for (int i = 0; i <= d; ++i) {
      v[i] = vertex(s[i]);
      lift[i] = dot(v[i], v[i]);
    }
    // phi's gradient on this simplex: grad L - 2x, with L the interpolation of |g|^2.
    const auto l0 = barycentric(v, d, v[0]);
    if (!l0) continue;  // degenerate (flat) simplex
    vec grad{};
    for (int a = 0; a < d; ++a) {
      vec probe = v[0];
      probe[a] += 1.0;
      const auto l = *barycentric(v, d, probe);
      double value = 0.0;
      for (int i = 0; i <= d; ++i) value += l[i] * lift[i];
      grad[a] = (value - lift[0]) - 2.0 * x[a];
    }
    candidates.clear();
    candidates.push_back(x);
    for (int i = 0; i <= d; ++i) {
      if (norm((v[i] - x)) <= eps) candidates.push_back(v[i]);
    }
    for (int i = 0; i <= d; ++i) {
      for (int j = i + 1; j <= d; ++j) {
        // Segment v_i + t (v_j - v_i) meets the sphere |y - x| = eps.
        const vec e = (v[j] - v[i]), w = (v[i] - x);
        const double qa = dot(e, e), qb = 2 * dot(e, w), qc = dot(w, w) - eps * eps;
        const double disc = qb * qb - 4 * qa * qc;
        if (qa == 0 || disc < 0) continue;
        for (double sign : {-1.0, 1.0}) {
          const double t = (-qb + sign * std::sqrt(disc)) / (2 * qa);
          if (t >= 0 && t <= 1) candidates.push_back(v[i] + e * t);
        }
      }
    }
    const double gnorm = norm(grad);
    if (gnorm > 0) candidates.push_back(x + grad * (-eps / gnorm));
    if (d == 3) {
      for (int skip = 0; skip < 4; ++skip) {
        std::array<vec, 3> f{};
        int n = 0;
        for (int i = 0; i < 4; ++i) {
          if (i != skip) f[n++] = v[i];
        }
        vec nrm = cross((f[1] - f[0]), (f[2] - f[0]));
        const double nn = norm(nrm);
        if (nn == 0) continue;
        nrm = {nrm[0] / nn, nrm[1] / nn, nrm[2] / nn};
        const double dist = dot((x - f[0]), nrm);
        if (std::abs(dist) > eps) continue;
        const vec centre = x + nrm * (-dist);
        const double radius = std::sqrt(eps * eps - dist * dist);
        const vec g_plane = grad + nrm * (-dot(grad, nrm));
        const double gp = norm(g_plane);
        if (gp > 0) candidates.push_back(centre + g_plane * (-radius / gp));
      }
    }
    const double scale = std::max(1.0, norm((v[1] - v[0])));
    for (const auto& y : candidates) {
      if (norm((y - x)) > eps * (1 + 1e-12) + 1e-15) continue;
      const auto l = barycentric(v, d, y);
      if (!l) continue;
      bool inside = true;
      for (int i = 0; i <= d; ++i) inside &= (*l)[i] >= -inside_tolerance * scale;
      if (!inside) continue;
      double objective = 0.0;  // sum_k p_k |g_k - x|^2 with p = l
      for (int i = 0; i <= d; ++i) objective += (*l)[i] * dot((v[i] - x), (v[i] - x));
      if (objective < best) {
        best = objective;
        out.count = d + 1;
        for (int i = 0; i <= d; ++i) {
          out.index[i] = s[i];
          out.weight[i] = (*l)[i];
        }
      }
    }
  }
  CSIPOS_CHECK(std::isfinite(best), "no feasible target near x (is x inside the hull?)");
  tidy(out);
}

target_builder::target_builder(const grid& g, const target_config& config)
    : impl_(std::make_unique<impl>()) {
  if (!(config.epsilon_m >= 0.0) || !std::isfinite(config.epsilon_m)) {
    raise("target_config::epsilon_m = {}; must be finite and >= 0", config.epsilon_m);
  }
  impl_->g = g;
  impl_->config = config;
  impl_->d = g.num_dims;
  CSIPOS_CHECK(g.num_dims == 2 || g.num_dims == 3);
  if (!g.is_regular() || config.epsilon_m > 0.0) impl_->triangulate();
  if (g.is_regular() && config.epsilon_m > 0.0 && impl_->hull.empty()) raise("degenerate grid");
}

target_builder::~target_builder() = default;
target_builder::target_builder(target_builder&&) noexcept = default;

const grid& target_builder::points() const { return impl_->g; }
const target_config& target_builder::config() const { return impl_->config; }

target_status target_builder::target(std::span<const double> x_in, sparse_pmf& out) const {
  const auto& s = *impl_;
  CSIPOS_CHECK_EQ(x_in.size(), static_cast<std::size_t>(s.d));
  vec x = load(x_in, s.d);
  target_status status = target_status::inside;
  out = sparse_pmf{};
  if (s.g.is_regular()) {
    bool outside = false;
    for (int a = 0; a < s.d; ++a) {
      const double lo = s.g.origin_m[a];
      const double hi = s.g.origin_m[a] + s.g.spacing_m[a] * (s.g.shape[a] - 1);
      const double tol = 1e-9 * std::max(1.0, hi - lo);
      if (x[a] < lo - tol || x[a] > hi + tol) outside = true;
      x[a] = std::clamp(x[a], lo, hi);  // the projection onto a box is the clamp
    }
    if (outside) {
      if (s.config.outside == outside_policy::reject) return target_status::rejected;
      status = target_status::projected;
    }
    if (s.config.epsilon_m == 0.0) {
      s.multilinear(x, out);
      return status;
    }
    s.minimise_in_ball(x, out);
    return status;
  }
  if (!s.locate(x, out)) {
    if (s.config.outside == outside_policy::reject) return target_status::rejected;
    x = s.project_to_hull(x, out);
    status = target_status::projected;
    if (s.config.epsilon_m == 0.0) return status;
  } else if (s.config.epsilon_m == 0.0) {
    return status;
  }
  s.minimise_in_ball(x, out);
  return status;
}

target_counts target_builder::targets(std::span<const double> positions, std::span<float> pmfs,
                                      std::span<std::uint8_t> kept) const {
  const std::size_t d = static_cast<std::size_t>(impl_->d);
  const std::size_t k = impl_->g.size();
  const std::size_t n = positions.size() / d;
  CSIPOS_CHECK_EQ(pmfs.size(), n * k);
  CSIPOS_CHECK_EQ(kept.size(), n);
  std::fill(pmfs.begin(), pmfs.end(), 0.0f);
  target_counts counts;
  sparse_pmf p;
  for (std::size_t i = 0; i < n; ++i) {
    const auto status = target(positions.subspan(i * d, d), p);
    kept[i] = status != target_status::rejected;
    switch (status) {
      case target_status::inside: ++counts.inside; break;
      case target_status::projected: ++counts.projected; break;
      case target_status::rejected: ++counts.rejected; continue;
    }
    for (int j = 0; j < p.count; ++j) pmfs[i * k + p.index[j]] += static_cast<float>(p.weight[j]);
  }
  return counts;
}

double variance_about(const grid& g, const sparse_pmf& p, std::span<const double> x) {
  double v = 0.0;
  for (int j = 0; j < p.count; ++j) {
    double d2 = 0.0;
    for (int a = 0; a < g.num_dims; ++a) {
      const double diff = g.point(p.index[j])[a] - x[a];
      d2 += diff * diff;
    }
    v += p.weight[j] * d2;
  }
  return v;
}

}  // namespace csipos::grid
