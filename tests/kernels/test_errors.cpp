// Argument checking: every malformed argument throws c10::Error naming the argument.
#include <ATen/ATen.h>
#include <c10/util/Exception.h>
#include <catch2/catch.hpp>

#include "kernels_test_util.h"

using namespace dmcf::test;
using Catch::Matchers::Contains;

namespace {

// A valid cconv call; each test breaks one argument.
struct CconvArgs {
  at::Tensor filters = at::randn({2, 2, 2, 3, 4});
  at::Tensor out_positions = at::rand({5, 3});
  at::Tensor extents = at::full({1, 1}, 0.5);
  at::Tensor offset = at::zeros({3});
  at::Tensor inp_positions = at::rand({6, 3});
  at::Tensor inp_features = at::randn({6, 3});
  at::Tensor inp_importance = at::empty({0});
  at::Tensor neighbors_index = at::tensor(std::vector<int64_t>{0, 1, 2, 5, 3}, i64()).to(at::kInt);
  at::Tensor neighbors_importance = at::empty({0});
  at::Tensor neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 2, 2, 3, 5, 5}, i64());
  bool align_corners = false;
  std::string mapping = "ball_to_cube_radial";
  bool normalize = false;
  std::string interpolation = "linear";

  at::Tensor call() const {
    return dmcf::ops::cconv(filters, out_positions, extents, offset, inp_positions, inp_features, inp_importance,
                            neighbors_index, neighbors_importance, neighbors_row_splits, align_corners, mapping,
                            normalize, interpolation);
  }
};

struct AsccArgs {
  at::Tensor filters = at::randn({2, 2, 2, 3, 4});
  at::Tensor positions = at::rand({5, 3});
  at::Tensor extents = at::full({1, 1}, 0.5);
  at::Tensor features = at::randn({5, 3});
  at::Tensor neighbors_index = at::tensor(std::vector<int64_t>{1, 0, 3, 4, 2}, i64()).to(at::kInt);
  at::Tensor neighbors_importance = at::empty({0});
  at::Tensor neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 1, 2, 3, 4, 5}, i64());
  std::string mapping = "ball_to_cube_volume_preserving";
  std::string interpolation = "linear";

  at::Tensor call() const {
    return dmcf::ops::ascc(filters, positions, extents, features, neighbors_index, neighbors_importance,
                           neighbors_row_splits, true, mapping, interpolation);
  }
};

}  // namespace

#define DMCF_REQUIRE_ERROR(expr, name)            \
  do {                                             \
    REQUIRE_THROWS_AS(expr, c10::Error);           \
    REQUIRE_THROWS_WITH(expr, Contains(name));     \
  } while (0)

TEST_CASE("cconv - the valid baseline call works", "[ops]") {
  CconvArgs a;
  const at::Tensor out = a.call();
  CHECK(out.sizes() == at::IntArrayRef({5, 4}));
  a.neighbors_index = a.neighbors_index.to(at::kLong);
  CHECK(a.call().sizes() == at::IntArrayRef({5, 4}));
  AsccArgs b;
  CHECK(b.call().sizes() == at::IntArrayRef({5, 4}));
}

TEST_CASE("cconv rejects malformed arguments", "[ops]") {
  at::manual_seed(71);
  CconvArgs a;
  SECTION("filters rank") {
    a.filters = at::randn({2, 2, 3, 4});
    DMCF_REQUIRE_ERROR(a.call(), "filters");
  }
  SECTION("filters Cin does not match the features") {
    a.filters = at::randn({2, 2, 2, 2, 4});
    REQUIRE_THROWS_AS(a.call(), c10::Error);
    REQUIRE_THROWS_WITH(a.call(), Contains("filters") || Contains("inp_features"));
  }
  SECTION("out_positions shape") {
    a.out_positions = at::rand({5, 2});
    DMCF_REQUIRE_ERROR(a.call(), "out_positions");
  }
  SECTION("inp_positions shape") {
    a.inp_positions = at::rand({6});
    DMCF_REQUIRE_ERROR(a.call(), "inp_positions");
  }
  SECTION("inp_features rows do not match the input points") {
    a.inp_features = at::randn({7, 3});
    DMCF_REQUIRE_ERROR(a.call(), "inp_features");
  }
  SECTION("inp_features dtype") {
    a.inp_features = at::randn({6, 3}).to(at::kDouble);
    REQUIRE_THROWS_AS(a.call(), c10::Error);
  }
  SECTION("extents shape [2,1] for 5 outputs") {
    a.extents = at::full({2, 1}, 0.5);
    DMCF_REQUIRE_ERROR(a.call(), "extents");
  }
  SECTION("extents shape [1,2]") {
    a.extents = at::full({1, 2}, 0.5);
    DMCF_REQUIRE_ERROR(a.call(), "extents");
  }
  SECTION("extents rank 1") {
    a.extents = at::full({1}, 0.5);
    DMCF_REQUIRE_ERROR(a.call(), "extents");
  }
  SECTION("offset shape") {
    a.offset = at::zeros({2});
    DMCF_REQUIRE_ERROR(a.call(), "offset");
  }
  SECTION("inp_importance size") {
    a.inp_importance = at::ones({5});
    DMCF_REQUIRE_ERROR(a.call(), "inp_importance");
  }
  SECTION("neighbors_importance size") {
    a.neighbors_importance = at::ones({4});
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_importance");
  }
  SECTION("neighbors_index out of range") {
    a.neighbors_index = at::tensor(std::vector<int64_t>{0, 1, 2, 6, 3}, i64()).to(at::kInt);
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_index");
  }
  SECTION("neighbors_index negative") {
    a.neighbors_index = at::tensor(std::vector<int64_t>{0, -1, 2, 5, 3}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_index");
  }
  SECTION("neighbors_index dtype") {
    a.neighbors_index = a.neighbors_index.to(at::kFloat);
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_index");
  }
  SECTION("neighbors_index rank") {
    a.neighbors_index = a.neighbors_index.view({5, 1});
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_index");
  }
  SECTION("neighbors_row_splits size does not match the outputs") {
    a.neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 2, 3, 5, 5}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_row_splits");
  }
  SECTION("neighbors_row_splits not monotone") {
    a.neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 3, 2, 3, 5, 5}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_row_splits");
  }
  SECTION("neighbors_row_splits do not end at the edge count") {
    a.neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 2, 2, 3, 4, 4}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_row_splits");
  }
  SECTION("neighbors_row_splits do not start at 0") {
    a.neighbors_row_splits = at::tensor(std::vector<int64_t>{1, 2, 2, 3, 5, 5}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_row_splits");
  }
  SECTION("unknown coordinate mapping") {
    a.mapping = "ball_to_sphere";
    DMCF_REQUIRE_ERROR(a.call(), "coordinate_mapping");
  }
  SECTION("unknown interpolation") {
    a.interpolation = "cubic";
    DMCF_REQUIRE_ERROR(a.call(), "interpolation");
  }
}

TEST_CASE("ascc rejects malformed arguments", "[ops]") {
  at::manual_seed(72);
  AsccArgs a;
  SECTION("filters rank") {
    a.filters = at::randn({2, 2, 3, 4});
    DMCF_REQUIRE_ERROR(a.call(), "filters");
  }
  SECTION("positions shape") {
    a.positions = at::rand({5, 4});
    DMCF_REQUIRE_ERROR(a.call(), "positions");
  }
  SECTION("features rows") {
    a.features = at::randn({4, 3});
    DMCF_REQUIRE_ERROR(a.call(), "features");
  }
  SECTION("extents shape") {
    a.extents = at::full({3, 3}, 0.5);
    DMCF_REQUIRE_ERROR(a.call(), "extents");
  }
  SECTION("neighbors_index out of range") {
    a.neighbors_index = at::tensor(std::vector<int64_t>{1, 0, 3, 5, 2}, i64()).to(at::kInt);
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_index");
  }
  SECTION("neighbors_importance size") {
    a.neighbors_importance = at::ones({6});
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_importance");
  }
  SECTION("neighbors_row_splits size") {
    a.neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 1, 2, 5}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_row_splits");
  }
  SECTION("neighbors_row_splits not monotone") {
    a.neighbors_row_splits = at::tensor(std::vector<int64_t>{0, 2, 1, 3, 4, 5}, i64());
    DMCF_REQUIRE_ERROR(a.call(), "neighbors_row_splits");
  }
  SECTION("unknown coordinate mapping") {
    a.mapping = "nope";
    DMCF_REQUIRE_ERROR(a.call(), "coordinate_mapping");
  }
  SECTION("unknown interpolation") {
    a.interpolation = "nope";
    DMCF_REQUIRE_ERROR(a.call(), "interpolation");
  }
}

TEST_CASE("radius_search, transpose_neighbors and query_points reject malformed arguments", "[ops]") {
  const at::Tensor pts = at::rand({10, 3}), qs = at::rand({4, 3});
  DMCF_REQUIRE_ERROR(dmcf::ops::radius_search(at::rand({10, 2}), qs, 0.1), "points");
  DMCF_REQUIRE_ERROR(dmcf::ops::radius_search(at::rand({10}), qs, 0.1), "points");
  DMCF_REQUIRE_ERROR(dmcf::ops::radius_search(pts, at::rand({4, 4}), 0.1), "queries");
  DMCF_REQUIRE_ERROR(dmcf::ops::radius_search(pts, qs, -0.1), "radius");
  REQUIRE_THROWS_AS(dmcf::ops::radius_search(pts, qs.to(at::kDouble), 0.1), c10::Error);
  const auto nb = dmcf::ops::radius_search(pts, qs, 0.5);
  DMCF_REQUIRE_ERROR(dmcf::ops::transpose_neighbors(nb.index, nb.row_splits, 3), "neighbors_index");
  DMCF_REQUIRE_ERROR(dmcf::ops::transpose_neighbors(nb.index.to(at::kFloat), nb.row_splits, 10), "neighbors_index");
  DMCF_REQUIRE_ERROR(dmcf::ops::transpose_neighbors(nb.index, nb.row_splits + 1, 10), "neighbors_row_splits");
  DMCF_REQUIRE_ERROR(dmcf::ops::transpose_neighbors(nb.index, nb.row_splits.view({1, -1}), 10),
                     "neighbors_row_splits");
  DMCF_REQUIRE_ERROR(dmcf::ops::transpose_neighbors(nb.index, nb.row_splits, -1), "num_points");
  DMCF_REQUIRE_ERROR(dmcf::ops::query_points(at::rand({10, 2}), {0.1, 0.1, 0.1}, 2), "positions");
  DMCF_REQUIRE_ERROR(dmcf::ops::query_points(pts, {0.1, 0.1}, 2), "voxel_size");
  DMCF_REQUIRE_ERROR(dmcf::ops::query_points(pts, {0.1, -0.1, 0.1}, 2), "voxel_size");
  DMCF_REQUIRE_ERROR(dmcf::ops::query_points(pts, {0.1, 0.1, 0.1}, 0), "stride");
}
