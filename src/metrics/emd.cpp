// Earth mover's distance: an exact dense assignment, and the block approximation for large n (metrics.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "metrics/checks.h"
#include "metrics/metrics.h"

namespace dmcf::metrics {
namespace {

// Coordinates in double precision, one array per axis (the cost rows vectorise over gt points).
struct Coords {
  int dim = 0;
  std::vector<double> axis[3];
};

Coords gather(Points p, const std::vector<int64_t>& index) {
  Coords c;
  c.dim = p.dim;
  for (int a = 0; a < p.dim; ++a) {
    c.axis[a].resize(index.size());
    for (size_t k = 0; k < index.size(); ++k) c.axis[a][k] = p.data[index[k] * p.dim + a];
  }
  return c;
}

// Euclidean distances from row point r of `rows` to every point of `cols`.
void cost_row(const Coords& rows, int64_t r, const Coords& cols, double* out) {
  const int64_t m = int64_t(cols.axis[0].size());
  const double x = rows.axis[0][r], y = rows.axis[1][r];
  const double* cx = cols.axis[0].data();
  const double* cy = cols.axis[1].data();
  if (rows.dim == 2) {
#pragma omp simd
    for (int64_t j = 0; j < m; ++j) out[j] = std::sqrt((cx[j] - x) * (cx[j] - x) + (cy[j] - y) * (cy[j] - y));
  } else {
    const double z = rows.axis[2][r];
    const double* cz = cols.axis[2].data();
#pragma omp simd
    for (int64_t j = 0; j < m; ++j)
      out[j] = std::sqrt((cx[j] - x) * (cx[j] - x) + (cy[j] - y) * (cy[j] - y) + (cz[j] - z) * (cz[j] - z));
  }
}

// Minimum-cost perfect matching of rows to columns (equal counts) by shortest augmenting paths with dual
// potentials u (rows) and v (columns): each row is added by a Dijkstra search over reduced costs
// c(i, j) - u_i - v_j >= 0 until a free column is reached, then the path is flipped. Returns the column of
// each row.
std::vector<int64_t> solve_assignment(const Coords& rows, const Coords& cols) {
  const int64_t n = int64_t(rows.axis[0].size());
  const double inf = std::numeric_limits<double>::infinity();
  const size_t cols_n = size_t(n);
  std::vector<double> u(cols_n, 0), v(cols_n + 1, 0), min_reduced(cols_n), cost(cols_n);
  std::vector<int64_t> row_of(cols_n + 1, -1), prev(cols_n);  // column n is the virtual start column
  std::vector<char> visited(cols_n + 1);
  for (int64_t i = 0; i < n; ++i) {
    row_of[size_t(n)] = i;
    int64_t j0 = n;
    std::fill(min_reduced.begin(), min_reduced.end(), inf);
    std::fill(visited.begin(), visited.end(), 0);
    do {
      visited[size_t(j0)] = 1;
      const int64_t i0 = row_of[size_t(j0)];
      cost_row(rows, i0, cols, cost.data());
      double delta = inf;
      int64_t j1 = -1;
      const double ui = u[size_t(i0)];
      for (int64_t j = 0; j < n; ++j) {
        if (visited[size_t(j)]) continue;
        const double reduced = cost[size_t(j)] - ui - v[size_t(j)];
        if (reduced < min_reduced[size_t(j)]) {
          min_reduced[size_t(j)] = reduced;
          prev[size_t(j)] = j0;
        }
        if (min_reduced[size_t(j)] < delta) {
          delta = min_reduced[size_t(j)];
          j1 = j;
        }
      }
      for (int64_t j = 0; j <= n; ++j) {
        if (visited[size_t(j)]) {
          u[size_t(row_of[size_t(j)])] += delta;
          v[size_t(j)] -= delta;
        } else {
          min_reduced[size_t(j)] -= delta;
        }
      }
      j0 = j1;
    } while (row_of[size_t(j0)] != -1);
    while (j0 != n) {  // flip the augmenting path back to the start column
      const int64_t j1 = prev[size_t(j0)];
      row_of[size_t(j0)] = row_of[size_t(j1)];
      j0 = j1;
    }
  }
  std::vector<int64_t> col_of(cols_n);
  for (int64_t j = 0; j < n; ++j) col_of[size_t(row_of[size_t(j)])] = j;
  return col_of;
}

double distance(Points a, int64_t i, Points b, int64_t j) {
  double d2 = 0;
  for (int k = 0; k < a.dim; ++k) {
    const double d = double(a.data[i * a.dim + k]) - b.data[j * b.dim + k];
    d2 += d * d;
  }
  return std::sqrt(d2);
}

// Exact assignment of the pred points `pi` to the gt points `gi` (equal counts); writes match[pi[k]].
void solve_block(Points pred, Points gt, const std::vector<int64_t>& pi, const std::vector<int64_t>& gi,
                 std::vector<int64_t>& match) {
  const std::vector<int64_t> col = solve_assignment(gather(pred, pi), gather(gt, gi));
  for (size_t k = 0; k < pi.size(); ++k) match[size_t(pi[k])] = gi[size_t(col[k])];
}

// Key coordinates of items for the spatial bisection: [items, dim].
struct Keys {
  int dim = 0;
  std::vector<double> x;
  double at(int64_t item, int a) const { return x[size_t(item * dim + a)]; }
};

// Splits two equally long item lists (keyed by ka and kb) recursively at the median of the widest axis of
// their union, with equal counts on both sides, into groups of at most `block` items.
void bisect(const Keys& ka, std::vector<int64_t> a, const Keys& kb, std::vector<int64_t> b, int64_t block,
            std::vector<std::pair<std::vector<int64_t>, std::vector<int64_t>>>& groups) {
  if (int64_t(a.size()) <= block) {
    groups.emplace_back(std::move(a), std::move(b));
    return;
  }
  int axis = 0;
  double widest = -1;
  for (int d = 0; d < ka.dim; ++d) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int64_t i : a) lo = std::min(lo, ka.at(i, d)), hi = std::max(hi, ka.at(i, d));
    for (int64_t i : b) lo = std::min(lo, kb.at(i, d)), hi = std::max(hi, kb.at(i, d));
    if (hi - lo > widest) widest = hi - lo, axis = d;
  }
  const size_t half = a.size() / 2;
  auto split = [&](const Keys& k, std::vector<int64_t>& items) {
    std::nth_element(items.begin(), items.begin() + std::ptrdiff_t(half), items.end(),
                     [&](int64_t p, int64_t q) { return k.at(p, axis) < k.at(q, axis); });
    return std::vector<int64_t>(items.begin() + std::ptrdiff_t(half), items.end());
  };
  std::vector<int64_t> a_hi = split(ka, a), b_hi = split(kb, b);
  a.resize(half);
  b.resize(half);
  bisect(ka, std::move(a), kb, std::move(b), block, groups);
  bisect(ka, std::move(a_hi), kb, std::move(b_hi), block, groups);
}

Keys keys_of(Points p) {
  Keys k;
  k.dim = p.dim;
  k.x.assign(p.data, p.data + p.n * p.dim);
  return k;
}

// Midpoints of the matched pairs (pred i, gt match[i]), rotated by `angle` about the z axis (and tilted
// about x in 3D), so each pass cuts the pairs along other planes than the last.
Keys pair_keys(Points pred, Points gt, const std::vector<int64_t>& match, double angle) {
  Keys k;
  k.dim = pred.dim;
  k.x.resize(size_t(pred.n * pred.dim));
  const double c = std::cos(angle), s = std::sin(angle);
  for (int64_t i = 0; i < pred.n; ++i) {
    double m[3] = {0, 0, 0};
    for (int a = 0; a < pred.dim; ++a) m[a] = 0.5 * (double(pred.data[i * pred.dim + a]) + gt.data[match[size_t(i)] * gt.dim + a]);
    double r[3] = {c * m[0] - s * m[1], s * m[0] + c * m[1], m[2]};
    if (pred.dim == 3) {
      const double y = r[1], z = r[2];
      r[1] = c * y - s * z;
      r[2] = s * y + c * z;
    }
    for (int a = 0; a < pred.dim; ++a) k.x[size_t(i * pred.dim + a)] = r[a];
  }
  return k;
}

void solve_groups(Points pred, Points gt, const std::vector<std::pair<std::vector<int64_t>, std::vector<int64_t>>>& groups,
                  std::vector<int64_t>& match) {
#pragma omp parallel for schedule(dynamic, 1)
  for (size_t g = 0; g < groups.size(); ++g) solve_block(pred, gt, groups[g].first, groups[g].second, match);
}

std::vector<int64_t> approximate_assignment(Points pred, Points gt, const EmdOptions& options) {
  std::vector<int64_t> all(size_t(pred.n));
  std::iota(all.begin(), all.end(), 0);
  std::vector<int64_t> match(size_t(pred.n));
  std::vector<std::pair<std::vector<int64_t>, std::vector<int64_t>>> groups;
  bisect(keys_of(pred), all, keys_of(gt), all, options.block_size, groups);
  solve_groups(pred, gt, groups, match);
  const double golden = 2.399963229728653;  // radians; successive passes cut along well-spread directions
  for (int pass = 1; pass <= options.refine_passes; ++pass) {
    // Group pairs (one list of pair ids used for both sides), then re-solve among their pred and gt points.
    const Keys k = pair_keys(pred, gt, match, golden * pass);
    groups.clear();
    bisect(k, all, k, all, options.block_size, groups);
    for (auto& g : groups) {
      g.second = g.first;
      for (int64_t& j : g.second) j = match[size_t(j)];
    }
    solve_groups(pred, gt, groups, match);
  }
  return match;
}

}  // namespace

EmdResult emd(Points pred, Points gt, const EmdOptions& options) {
  detail::check_pair("emd", pred, gt, true);
  if (options.exact_max_n < 0 || options.block_size < 1 || options.refine_passes < 0)
    detail::fail("emd", "options need exact_max_n >= 0, block_size >= 1 and refine_passes >= 0, got " +
                            std::to_string(options.exact_max_n) + ", " + std::to_string(options.block_size) + ", " +
                            std::to_string(options.refine_passes));
  EmdResult r;
  r.exact = pred.n <= options.exact_max_n;
  std::vector<int64_t> match;
  if (r.exact) {
    std::vector<int64_t> all(size_t(pred.n));
    std::iota(all.begin(), all.end(), 0);
    match.resize(all.size());
    solve_block(pred, gt, all, all, match);
  } else {
    match = approximate_assignment(pred, gt, options);
  }
  double sum = 0;
  for (int64_t i = 0; i < pred.n; ++i) sum += distance(pred, i, gt, match[size_t(i)]);
  r.value = sum / double(pred.n);
  return r;
}

}  // namespace dmcf::metrics
