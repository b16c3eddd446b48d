// dmcf::ops::radius_search against brute force (cconv.md 3) and dmcf::ops::query_points against the naive
// voxel lattice (cconv.md 5).
#include <ATen/ATen.h>
#include <catch2/catch.hpp>

#include <set>
#include <tuple>

#include "kernels_test_util.h"

using namespace dmcf::test;
namespace naive = dmcf::naive;

namespace {

void check_search(const at::Tensor& points, const at::Tensor& queries, double radius, bool ignore_query_point) {
  const dmcf::ops::Neighbors got = dmcf::ops::radius_search(points, queries, radius, ignore_query_point, true);
  const naive::Neighbors want = naive::naive_radius_search(points, queries, radius, ignore_query_point);
  INFO("points " << points.size(0) << ", queries " << queries.size(0) << ", radius " << radius
                 << ", ignore_query_point " << ignore_query_point << ", " << want.index.size(0) << " pairs");
  CHECK(got.index.scalar_type() == at::kInt);
  CHECK(got.row_splits.scalar_type() == at::kLong);
  CHECK(got.distances.scalar_type() == points.scalar_type());
  REQUIRE(got.row_splits.sizes() == want.row_splits.sizes());
  CHECK(at::equal(got.row_splits, want.row_splits));
  REQUIRE(got.index.sizes() == want.index.sizes());
  CHECK(at::equal(got.index.to(at::kLong), want.index));  // same pairs, rows sorted by point index
  REQUIRE(got.distances.sizes() == want.distances.sizes());
  if (want.distances.numel() > 0) {
    const double tol = points.scalar_type() == at::kFloat ? 1e-6 : 1e-14;
    const double err = (got.distances.to(at::kDouble) - want.distances.to(at::kDouble)).abs().max().item<double>();
    CHECK(err <= tol * std::max(1.0, radius * radius));
  }
  // Without distances: the same lists, no distances.
  const dmcf::ops::Neighbors nd = dmcf::ops::radius_search(points, queries, radius, ignore_query_point, false);
  CHECK(at::equal(nd.row_splits, got.row_splits));
  CHECK(at::equal(nd.index, got.index));
  CHECK(nd.distances.numel() == 0);
}

// Integer lattice keys of query points q = k * v + c (v = voxel_size * stride, 0 on ungridded axes).
std::set<std::tuple<int64_t, int64_t, int64_t>> lattice_keys(const at::Tensor& q, const at::Tensor& center,
                                                             const std::vector<double>& v, double* max_residual) {
  std::set<std::tuple<int64_t, int64_t, int64_t>> keys;
  const at::Tensor qd = q.to(at::kDouble);
  auto a = qd.accessor<double, 2>();
  auto c = center.accessor<double, 1>();
  for (int64_t i = 0; i < qd.size(0); ++i) {
    int64_t k[3];
    for (int ax = 0; ax < 3; ++ax) {
      if (v[ax] > 0) {
        const double t = (a[i][ax] - c[ax]) / v[ax];
        k[ax] = static_cast<int64_t>(std::llround(t));
        *max_residual = std::max(*max_residual, std::abs(t - double(k[ax])));
      } else {
        k[ax] = 0;
        *max_residual = std::max(*max_residual, std::abs(a[i][ax] - c[ax]));
      }
    }
    keys.insert({k[0], k[1], k[2]});
  }
  return keys;
}

void check_query_points(const at::Tensor& positions, const std::vector<double>& voxel_size, int64_t stride) {
  const at::Tensor got = dmcf::ops::query_points(positions, voxel_size, stride);
  const at::Tensor want = naive::naive_query_points(positions, voxel_size, stride);
  INFO(positions.size(0) << " positions, voxel (" << voxel_size[0] << ", " << voxel_size[1] << ", " << voxel_size[2]
                         << "), stride " << stride << ": " << got.size(0) << " query points, expected "
                         << want.size(0));
  REQUIRE(got.dim() == 2);
  REQUIRE(got.size(1) == 3);
  CHECK(got.scalar_type() == positions.scalar_type());
  const at::Tensor center = positions.to(at::kDouble).mean(0);
  std::vector<double> v(3);
  for (int a = 0; a < 3; ++a) v[a] = voxel_size[a] * double(stride);
  double res_got = 0.0, res_want = 0.0;
  const auto kg = lattice_keys(got, center, v, &res_got);
  const auto kw = lattice_keys(want, center, v, &res_want);
  // Deduplicated: no two outputs on the same lattice point.
  CHECK(static_cast<int64_t>(kg.size()) == got.size(0));
  {
    int only_got = 0, only_want = 0;
    for (const auto& k : kg) only_got += kw.count(k) ? 0 : 1;
    for (const auto& k : kw) only_want += kg.count(k) ? 0 : 1;
    INFO(only_got << " lattice points only in the op's output, " << only_want << " only in the reference");
    CHECK(only_got == 0);
    CHECK(only_want == 0);
  }
  // On the lattice (and the mean on ungridded axes), up to float rounding.
  const double tol = positions.scalar_type() == at::kFloat ? 1e-4 : 1e-9;
  CHECK(res_got <= tol);
  CHECK(res_want <= tol);
}

}  // namespace

TEST_CASE("radius_search matches brute force - random 3D points", "[ops]") {
  at::manual_seed(51);
  const at::Tensor pts = at::rand({60, 3}), qs = at::rand({35, 3});
  for (double r : {0.05, 0.2, 0.35}) {
    check_search(pts, qs, r, false);
    check_search(pts, qs, r, true);
    check_search(pts, pts, r, false);
    check_search(pts, pts, r, true);
  }
  check_search(pts.to(at::kDouble), qs.to(at::kDouble), 0.25, false);
  check_search(pts.to(at::kDouble), pts.to(at::kDouble), 0.25, true);
}

TEST_CASE("radius_search matches brute force - 2D points in 3D", "[ops]") {
  at::manual_seed(52);
  at::Tensor pts = at::rand({70, 3}), qs = at::rand({25, 3});
  pts.select(1, 2).zero_();
  qs.select(1, 2).zero_();
  for (double r : {0.1, 0.3}) {
    check_search(pts, qs, r, false);
    check_search(pts, pts, r, true);
  }
}

TEST_CASE("radius_search - duplicated points", "[ops]") {
  at::manual_seed(53);
  const at::Tensor base = at::rand({20, 3});
  // every point three times, interleaved
  const at::Tensor pts = at::cat({base, base.flip({0}), base}, 0);
  const at::Tensor qs = at::cat({base.slice(0, 0, 5), at::rand({10, 3})}, 0);
  check_search(pts, qs, 0.3, false);
  check_search(pts, pts, 0.3, false);
  check_search(pts, qs, 1e-6, false);
  const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(pts, qs, 1e-6, false, true);
  // a tiny radius: each of the first five queries finds exactly its three copies (distance 0, inclusive)
  const at::Tensor counts = nb.row_splits.slice(0, 1) - nb.row_splits.slice(0, 0, -1);
  CHECK(at::equal(counts.slice(0, 0, 5), at::full({5}, 3, i64())));
}

TEST_CASE("radius_search - points exactly on the radius are included", "[ops]") {
  // Lattice of spacing 1/4 (exact in binary) and radius 1/2: the distance-2 neighbours along the axes lie
  // exactly on the sphere, |d|^2 = 1/4 = r^2 exactly.
  std::vector<float> v;
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x) v.insert(v.end(), {0.25f * x, 0.25f * y, 0.25f * z});
  const at::Tensor lattice = at::tensor(v).view({125, 3});
  check_search(lattice, lattice, 0.5, false);
  check_search(lattice, lattice, 0.5, true);
  check_search(lattice.to(at::kDouble), lattice.to(at::kDouble), 0.5, false);
  const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(lattice, lattice, 0.5, false, true);
  // Centre point (2,2,2) = index 62: |k|^2 <= 4 -> 1 + 6 + 12 + 8 + 6 = 33 lattice points.
  CHECK(nb.row_splits[63].item<int64_t>() - nb.row_splits[62].item<int64_t>() == 33);
  // 2D, a dyadic 3-4-5 triangle: (0.375, 0.5, 0) from the origin at radius 0.625 exactly.
  const at::Tensor p2 = at::tensor(std::vector<float>{0, 0, 0, 0.375f, 0.5f, 0, 0.375f, 0.5001f, 0}).view({3, 3});
  const at::Tensor q2 = at::zeros({1, 3});
  const dmcf::ops::Neighbors n2 = dmcf::ops::radius_search(p2, q2, 0.625, false, true);
  REQUIRE(n2.index.numel() == 2);
  CHECK(n2.index[1].item<int>() == 1);
  CHECK(n2.distances[1].item<float>() == 0.390625f);
  check_search(p2, q2, 0.625, false);
}

TEST_CASE("radius_search - ignore_query_point drops exact coordinate matches", "[ops]") {
  at::manual_seed(54);
  const at::Tensor pts = at::rand({40, 3});
  // queries: copies of some points (shuffled) and fresh points
  const at::Tensor perm = at::randperm(40, i64()).slice(0, 0, 15);
  const at::Tensor qs = at::cat({pts.index_select(0, perm), at::rand({10, 3})}, 0);
  check_search(pts, qs, 0.3, true);
  const dmcf::ops::Neighbors with = dmcf::ops::radius_search(pts, qs, 0.3, false, true);
  const dmcf::ops::Neighbors without = dmcf::ops::radius_search(pts, qs, 0.3, true, true);
  // exactly one pair less for each of the 15 copied queries
  CHECK(with.index.numel() - without.index.numel() == 15);
}

TEST_CASE("radius_search - empty inputs and a radius covering everything", "[ops]") {
  at::manual_seed(55);
  const at::Tensor pts = at::rand({12, 3}), qs = at::rand({7, 3});
  SECTION("no points") {
    const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(at::zeros({0, 3}), qs, 0.5, false, true);
    CHECK(nb.index.numel() == 0);
    REQUIRE(nb.row_splits.sizes() == at::IntArrayRef({8}));
    CHECK(nb.row_splits.abs().max().item<int64_t>() == 0);
    check_search(at::zeros({0, 3}), qs, 0.5, false);
  }
  SECTION("no queries") {
    const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(pts, at::zeros({0, 3}), 0.5, false, true);
    CHECK(nb.index.numel() == 0);
    REQUIRE(nb.row_splits.sizes() == at::IntArrayRef({1}));
    CHECK(nb.row_splits[0].item<int64_t>() == 0);
  }
  SECTION("both empty") { check_search(at::zeros({0, 3}), at::zeros({0, 3}), 0.5, true); }
  SECTION("everything neighbours") {
    const dmcf::ops::Neighbors nb = dmcf::ops::radius_search(pts, qs, 10.0, false, true);
    CHECK(nb.index.numel() == 12 * 7);
    check_search(pts, qs, 10.0, false);
    check_search(pts, pts, 10.0, true);
  }
}

// transpose_neighbors of the lists of queries among points against the search with the two swapped: the
// same lists exactly, and the distances carried over by edge_of equal the swapped search's.
void check_transpose(const at::Tensor& points, const at::Tensor& queries, double radius) {
  const auto a = dmcf::ops::radius_search(points, queries, radius);
  const auto b = dmcf::ops::radius_search(queries, points, radius);
  INFO("points " << points.size(0) << ", queries " << queries.size(0) << ", radius " << radius << ", "
                 << a.index.size(0) << " pairs");
  for (const at::ScalarType index_type : {at::kInt, at::kLong}) {
    const auto t = dmcf::ops::transpose_neighbors(a.index.to(index_type), a.row_splits, points.size(0));
    CHECK(t.index.scalar_type() == index_type);
    CHECK(t.edge_of.scalar_type() == at::kLong);
    CHECK(at::equal(t.row_splits, b.row_splits));
    CHECK(at::equal(t.index.to(at::kInt), b.index));
    CHECK(at::equal(a.distances.index_select(0, t.edge_of), b.distances));
  }
  // Twice: the original lists; edge_of of the round trip is the identity.
  const auto t = dmcf::ops::transpose_neighbors(a.index, a.row_splits, points.size(0));
  const auto back = dmcf::ops::transpose_neighbors(t.index, t.row_splits, queries.size(0));
  CHECK(at::equal(back.index, a.index));
  CHECK(at::equal(back.row_splits, a.row_splits));
  CHECK(at::equal(t.edge_of.index_select(0, back.edge_of), at::arange(a.index.size(0))));
}

TEST_CASE("transpose_neighbors equals the search with points and queries swapped", "[ops]") {
  at::manual_seed(57);
  at::Tensor pts = at::rand({80, 3}), qs = at::rand({30, 3});
  pts[0].fill_(5);  // a point that no query lists: an empty transposed row
  qs[0].fill_(-5);  // a query without neighbours
  for (double r : {0.05, 0.2, 0.5}) check_transpose(pts, qs, r);
  check_transpose(pts.to(at::kDouble), qs.to(at::kDouble), 0.3);
  check_transpose(pts, pts, 0.2);
  // ~100k edges: the transposition runs on several threads (32k edges each), entries in the serial order.
  check_transpose(at::rand({1000, 3}), at::rand({3000, 3}), 0.2);
  // No edges at all.
  const auto t = dmcf::ops::transpose_neighbors(at::empty({0}, at::kInt), at::zeros({4}, at::kLong), 6);
  CHECK(t.index.numel() == 0);
  CHECK(at::equal(t.row_splits, at::zeros({7}, at::kLong)));
}

TEST_CASE("query_points match the naive voxel lattice - 3D", "[ops]") {
  at::manual_seed(61);
  const at::Tensor pos = 0.3 + 0.5 * at::rand({40, 3});
  check_query_points(pos, {0.05, 0.05, 0.05}, 2);
  check_query_points(pos, {0.05, 0.05, 0.05}, 4);
  check_query_points(pos, {0.02, 0.03, 0.05}, 2);
  check_query_points(pos.to(at::kDouble), {0.025, 0.025, 0.025}, 4);
  // a single point: its two hysteresis cells (or one) plus corners
  check_query_points(pos.slice(0, 0, 1), {0.05, 0.05, 0.05}, 2);
  // a particle thrown far away: the lattice's bounding box is too sparse for the occupancy mask
  const at::Tensor far = at::cat({pos, at::tensor(std::vector<float>{20.0f, -15.0f, 12.0f}).view({1, 3})});
  check_query_points(far, {0.05, 0.05, 0.05}, 2);
}

TEST_CASE("query_points - an axis with voxel size 0 is not gridded", "[ops]") {
  at::manual_seed(62);
  SECTION("2D data, z = 0") {
    at::Tensor pos = at::rand({50, 3});
    pos.select(1, 2).zero_();
    check_query_points(pos, {0.01, 0.01, 0.0}, 4);
    const at::Tensor q = dmcf::ops::query_points(pos, {0.01, 0.01, 0.0}, 8);
    CHECK(q.select(1, 2).abs().max().item<float>() == 0.0f);
  }
  SECTION("ungridded axis with varying coordinates: outputs sit at the mean") {
    const at::Tensor pos = at::rand({50, 3});
    check_query_points(pos, {0.02, 0.0, 0.03}, 2);
    const at::Tensor q = dmcf::ops::query_points(pos, {0.02, 0.0, 0.03}, 2);
    const float mean_y = pos.select(1, 1).mean().item<float>();
    CHECK((q.select(1, 1) - mean_y).abs().max().item<float>() <= 1e-6f);
  }
}

TEST_CASE("query_points - the hysteresis band adds neighbouring cells", "[ops]") {
  // One point (the mean of one point is the point): (p - c)/v = 0 on each axis, so its two cell vectors are
  // floor(-0.1) = (-1,-1,-1) and floor(0.1) = (0,0,0); with the corners {0,1}^3 that is {-1,0}^3 u {0,1}^3,
  // 15 distinct points.
  const at::Tensor p = at::tensor(std::vector<float>{0.3f, 0.4f, 0.5f}).view({1, 3});
  const at::Tensor q = dmcf::ops::query_points(p, {0.1, 0.1, 0.1}, 2);
  CHECK(q.size(0) == 15);
  check_query_points(p, {0.1, 0.1, 0.1}, 2);
}
