#include "checks.h"

#include <ATen/ATen.h>
#include <omp.h>

#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace dmcf {
namespace {

std::string shape_of(const at::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

// Smallest and largest value of a non-empty int32 or int64 tensor, copied to the host if it is elsewhere: one
// pass over the raw values, written so that GCC 12 vectorises it (std::min/max under omp simd ran scalar).
// at::aminmax and its two item() calls took 4 us for a 2,304-particle list's 30k edges and 12 us for its
// 117k corner cells; DMCF's step checks ~100 such tensors.
template <typename I>
std::pair<int64_t, int64_t> range_of(const I* v, int64_t n) {
  I mn = v[0], mx = v[0];
  for (int64_t i = 0; i < n; ++i) {
    mn = v[i] < mn ? v[i] : mn;
    mx = v[i] > mx ? v[i] : mx;
  }
  return {mn, mx};
}

// Above 64k values each thread takes a slice (one thread ran DMCF's 15k-particle lists slower than aminmax's
// two).
template <typename I>
std::pair<int64_t, int64_t> range_on_threads(const I* v, int64_t n) {
  std::vector<std::pair<int64_t, int64_t>> part(omp_get_max_threads(), range_of(v, 1));
#pragma omp parallel if (n > (1 << 16))
  {
    const int64_t t = omp_get_thread_num(), k = omp_get_num_threads();
    const int64_t lo = n * t / k, hi = n * (t + 1) / k;
    if (hi > lo) part[t] = range_of(v + lo, hi - lo);
  }
  std::pair<int64_t, int64_t> r = part[0];
  for (const auto& p : part) r = {std::min(r.first, p.first), std::max(r.second, p.second)};
  return r;
}

std::pair<int64_t, int64_t> value_range(const at::Tensor& t) {
  const at::Tensor c = t.cpu().contiguous();
  return c.scalar_type() == at::kInt ? range_on_threads(c.data_ptr<int32_t>(), c.numel())
                                     : range_on_threads(c.data_ptr<int64_t>(), c.numel());
}

[[noreturn]] void fail(const char* op, const char* arg, const std::string& expected, const std::string& got) {
  TORCH_CHECK(false, op, ": argument '", arg, "': expected ", expected, ", got ", got);
  __builtin_unreachable();
}

void require_defined(const char* op, const char* arg, const at::Tensor& t) {
  if (!t.defined()) fail(op, arg, "a tensor", "an undefined tensor");
}

// A tensor whose sizes must match `expected` (-1: any size).
void check_shape(const char* op, const char* arg, const at::Tensor& t, const std::vector<int64_t>& expected,
                 const char* meaning) {
  require_defined(op, arg, t);
  bool ok = t.dim() == static_cast<int64_t>(expected.size());
  for (size_t i = 0; ok && i < expected.size(); ++i) ok = expected[i] < 0 || t.size(i) == expected[i];
  if (ok) return;
  std::ostringstream e;
  e << "shape [";
  for (size_t i = 0; i < expected.size(); ++i) e << (i ? ", " : "") << (expected[i] < 0 ? std::string("*") : std::to_string(expected[i]));
  e << "] (" << meaning << ")";
  fail(op, arg, e.str(), shape_of(t));
}

void check_like(const char* op, const char* arg, const at::Tensor& t, const at::Tensor& ref, const char* ref_name) {
  if (t.scalar_type() != ref.scalar_type())
    fail(op, arg, std::string("dtype ") + c10::toString(ref.scalar_type()) + " (as " + ref_name + ")",
         c10::toString(t.scalar_type()));
  if (t.device() != ref.device())
    fail(op, arg, "device " + ref.device().str() + " (as " + ref_name + ")", t.device().str());
}

void check_floating(const char* op, const char* arg, const at::Tensor& t) {
  require_defined(op, arg, t);
  if (t.scalar_type() != at::kFloat && t.scalar_type() != at::kDouble)
    fail(op, arg, "dtype float32 or float64", c10::toString(t.scalar_type()));
}

// An importance vector: empty (all ones) or one value per element.
void check_importance(const char* op, const char* arg, const at::Tensor& t, int64_t n, const at::Tensor& ref,
                      const char* meaning, const char* ref_name = "filters") {
  require_defined(op, arg, t);
  if (!(t.dim() == 1 && (t.size(0) == 0 || t.size(0) == n)))
    fail(op, arg, "shape [0] or [" + std::to_string(n) + "] (" + meaning + ")", shape_of(t));
  check_like(op, arg, t, ref, ref_name);
}

void check_extents(const char* op, const at::Tensor& extents, int64_t num_out, const at::Tensor& ref,
                   const char* ref_name) {
  require_defined(op, "extents", extents);
  const bool ok = extents.dim() == 2 && (extents.size(0) == 1 || extents.size(0) == num_out) &&
                  (extents.size(1) == 1 || extents.size(1) == 3);
  if (!ok)
    fail(op, "extents", "shape [1 or " + std::to_string(num_out) + ", 1 or 3] (per output point and/or per axis)",
         shape_of(extents));
  check_like(op, "extents", extents, ref, ref_name);
}

// CSR neighbour lists of num_rows rows into num_sources points.
// The value checks of check_neighbors as one device-side summary: first and last split, count of decreasing
// steps, smallest and largest index; true when all hold.
bool device_neighbors_ok(const at::Tensor& index, const at::Tensor& splits, int64_t num_rows, int64_t num_sources) {
  const int64_t num_edges = index.size(0);
  std::vector<at::Tensor> parts{splits.slice(0, 0, 1), splits.slice(0, num_rows, num_rows + 1),
                                (splits.slice(0, 1) < splits.slice(0, 0, num_rows)).sum().to(at::kLong).view({1})};
  if (num_edges > 0) {
    const auto [lo, hi] = at::aminmax(index);
    parts.push_back(lo.to(at::kLong).view({1}));
    parts.push_back(hi.to(at::kLong).view({1}));
  }
  const at::Tensor summary = at::cat(parts).cpu();
  const int64_t* v = summary.data_ptr<int64_t>();
  return v[0] == 0 && v[1] == num_edges && v[2] == 0 && (num_edges == 0 || (v[3] >= 0 && v[4] < num_sources));
}

// The lists alone (index, row splits) on ref's device; returns the number of edges.
int64_t check_lists(const char* op, const at::Tensor& index, const at::Tensor& splits, int64_t num_rows,
                    int64_t num_sources, const at::Tensor& ref, Values values = Values::Read) {
  require_defined(op, "neighbors_index", index);
  require_defined(op, "neighbors_row_splits", splits);
  if (index.dim() != 1) fail(op, "neighbors_index", "a 1-D tensor [E]", shape_of(index));
  if (index.scalar_type() != at::kInt && index.scalar_type() != at::kLong)
    fail(op, "neighbors_index", "dtype int32 or int64", c10::toString(index.scalar_type()));
  if (splits.scalar_type() != at::kLong)
    fail(op, "neighbors_row_splits", "dtype int64", c10::toString(splits.scalar_type()));
  check_shape(op, "neighbors_row_splits", splits, {num_rows + 1}, "number of output points + 1");
  if (index.device() != ref.device()) fail(op, "neighbors_index", "device " + ref.device().str(), index.device().str());
  if (splits.device() != ref.device())
    fail(op, "neighbors_row_splits", "device " + ref.device().str(), splits.device().str());
  const int64_t num_edges = index.size(0);
  // On a device, one transfer of a summary instead of the splits and two scalars (each a host synchronisation);
  // only a failing check falls through to the host copy below, which names the first bad entry.
  if (!splits.is_cpu() && device_neighbors_ok(index, splits, num_rows, num_sources)) return num_edges;
  const at::Tensor s = splits.cpu();
  const int64_t* sp = s.data_ptr<int64_t>();
  if (sp[0] != 0) fail(op, "neighbors_row_splits", "a first entry of 0", std::to_string(sp[0]));
  if (sp[num_rows] != num_edges)
    fail(op, "neighbors_row_splits",
         "a last entry equal to the length of neighbors_index (" + std::to_string(num_edges) + ")",
         std::to_string(sp[num_rows]));
  for (int64_t r = 0; r < num_rows; ++r)
    if (sp[r + 1] < sp[r])
      fail(op, "neighbors_row_splits", "non-decreasing entries",
           "entry " + std::to_string(r + 1) + " = " + std::to_string(sp[r + 1]) + " < entry " + std::to_string(r) +
               " = " + std::to_string(sp[r]));
  if (num_edges > 0 && values == Values::Read) {
    const auto [mn, mx] = value_range(index);
    if (mn < 0 || mx >= num_sources)
      fail(op, "neighbors_index", "values in [0, " + std::to_string(num_sources) + ") (number of input points)",
           "values in [" + std::to_string(mn) + ", " + std::to_string(mx) + "]");
  }
  return num_edges;
}

int64_t check_neighbors(const char* op, const at::Tensor& index, const at::Tensor& importance,
                        const at::Tensor& splits, int64_t num_rows, int64_t num_sources, const at::Tensor& ref,
                        const char* ref_name = "filters", Values values = Values::Read) {
  const int64_t num_edges = check_lists(op, index, splits, num_rows, num_sources, ref, values);
  check_importance(op, "neighbors_importance", importance, num_edges, ref, "one value per edge", ref_name);
  return num_edges;
}

void check_positions(const char* op, const char* arg, const at::Tensor& t, int64_t n, const at::Tensor& ref,
                     const char* meaning, const char* ref_name = "filters") {
  check_shape(op, arg, t, {n, 3}, meaning);
  check_like(op, arg, t, ref, ref_name);
}

// What fixes a convolution's corners: positions, extents, offset, importances and lists (ref: the tensor
// whose dtype and device they share).
ConvSizes check_corner_inputs(const char* op, const at::Tensor& ref, const char* ref_name,
                              const at::Tensor& out_positions, const at::Tensor& extents, const at::Tensor& offset,
                              const at::Tensor& inp_positions, const at::Tensor& inp_importance,
                              const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
                              const at::Tensor& neighbors_row_splits, Values values = Values::Read) {
  ConvSizes s{};
  check_positions(op, "out_positions", out_positions, -1, ref, "output points x 3", ref_name);
  check_positions(op, "inp_positions", inp_positions, -1, ref, "input points x 3", ref_name);
  s.num_out = out_positions.size(0);
  s.num_inp = inp_positions.size(0);
  check_extents(op, extents, s.num_out, ref, ref_name);
  check_shape(op, "offset", offset, {3}, "a shift per axis");
  check_like(op, "offset", offset, ref, ref_name);
  check_importance(op, "inp_importance", inp_importance, s.num_inp, ref, "one value per input point", ref_name);
  s.num_edges = check_neighbors(op, neighbors_index, neighbors_importance, neighbors_row_splits, s.num_out, s.num_inp,
                                ref, ref_name, values);
  return s;
}

void check_filters(const char* op, const at::Tensor& filters) {
  check_floating(op, "filters", filters);
  if (filters.dim() != 5)
    fail(op, "filters", "a 5-D tensor [D, H, W, Cin, Cout]", shape_of(filters));
}

void check_grad(const char* op, const at::Tensor& grad, int64_t rows, int64_t cout, const at::Tensor& ref) {
  if (!grad.defined()) return;
  check_shape(op, "grad_output", grad, {rows, cout}, "output points x Cout");
  check_like(op, "grad_output", grad, ref, "filters");
}

}  // namespace

impl::Mapping parse_mapping(const char* op, c10::string_view name) {
  if (name == "ball_to_cube_radial") return impl::Mapping::BallToCubeRadial;
  if (name == "ball_to_cube_volume_preserving") return impl::Mapping::BallToCubeVolumePreserving;
  if (name == "identity") return impl::Mapping::Identity;
  fail(op, "coordinate_mapping", "one of ball_to_cube_radial, ball_to_cube_volume_preserving, identity",
       "'" + std::string(name) + "'");
}

impl::Interpolation parse_interpolation(const char* op, c10::string_view name) {
  if (name == "linear") return impl::Interpolation::Linear;
  if (name == "linear_border") return impl::Interpolation::LinearBorder;
  if (name == "nearest_neighbor") return impl::Interpolation::NearestNeighbor;
  fail(op, "interpolation", "one of linear, linear_border, nearest_neighbor", "'" + std::string(name) + "'");
}

ConvSizes check_cconv(const char* op, const at::Tensor& filters, const at::Tensor& out_positions,
                      const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                      const at::Tensor& inp_features, const at::Tensor& inp_importance,
                      const at::Tensor& neighbors_index, const at::Tensor& neighbors_importance,
                      const at::Tensor& neighbors_row_splits, const at::Tensor& grad_output, Values values) {
  check_filters(op, filters);
  ConvSizes s = check_corner_inputs(op, filters, "filters", out_positions, extents, offset, inp_positions,
                                    inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits,
                                    values);
  s.cin = filters.size(3);
  s.cout = filters.size(4);
  check_shape(op, "inp_features", inp_features, {s.num_inp, s.cin}, "input points x Cin of filters");
  check_like(op, "inp_features", inp_features, filters, "filters");
  check_grad(op, grad_output, s.num_out, s.cout, filters);
  return s;
}

int64_t check_conv_corners(const char* op, c10::ArrayRef<int64_t> kernel_size, const at::Tensor& out_positions,
                           const at::Tensor& extents, const at::Tensor& offset, const at::Tensor& inp_positions,
                           const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                           const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits) {
  bool ok = kernel_size.size() == 3;
  for (const int64_t k : kernel_size) ok = ok && k >= 1;
  if (!ok) {
    std::ostringstream got;
    got << kernel_size;
    fail(op, "kernel_size", "3 sizes >= 1 [D, H, W]", got.str());
  }
  check_floating(op, "out_positions", out_positions);
  return check_corner_inputs(op, out_positions, "out_positions", out_positions, extents, offset, inp_positions,
                             inp_importance, neighbors_index, neighbors_importance, neighbors_row_splits)
      .num_edges;
}

void check_given_corners(const char* op, const c10::optional<at::Tensor>& cells,
                         const c10::optional<at::Tensor>& weights, const at::Tensor& filters, int64_t num_edges,
                         int per_edge, Values values) {
  if (cells.has_value() != weights.has_value())
    fail(op, cells ? "corner_weights" : "corner_cells", "a tensor (corner_cells and corner_weights come together)",
         "None");
  if (!cells) return;
  const std::string meaning = "edges x " + std::to_string(per_edge) + " corners";
  check_shape(op, "corner_cells", *cells, {num_edges, per_edge}, meaning.c_str());
  if (cells->scalar_type() != at::kInt) fail(op, "corner_cells", "dtype int32", c10::toString(cells->scalar_type()));
  if (cells->device() != filters.device())
    fail(op, "corner_cells", "device " + filters.device().str() + " (as filters)", cells->device().str());
  check_shape(op, "corner_weights", *weights, {num_edges, per_edge}, meaning.c_str());
  check_like(op, "corner_weights", *weights, filters, "filters");
  // The CPU engine indexes its im2col rows with the cells, zero weights included.
  if (cells->is_cpu() && cells->numel() > 0 && values == Values::Read) {
    const auto [mn, mx] = value_range(*cells);
    const int64_t num_cells = filters.size(0) * filters.size(1) * filters.size(2);
    if (mn < 0 || mx >= num_cells)
      fail(op, "corner_cells", "values in [0, " + std::to_string(num_cells) + ") (the kernel's cells)",
           "values in [" + std::to_string(mn) + ", " + std::to_string(mx) + "]");
  }
}

ConvSizes check_ascc(const char* op, const at::Tensor& filters, const at::Tensor& positions,
                     const at::Tensor& extents, const at::Tensor& features, const at::Tensor& neighbors_index,
                     const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                     const at::Tensor& grad_output) {
  check_filters(op, filters);
  ConvSizes s{};
  s.cin = filters.size(3);
  s.cout = filters.size(4);
  check_positions(op, "positions", positions, -1, filters, "points x 3");
  s.num_out = s.num_inp = positions.size(0);
  check_shape(op, "features", features, {s.num_out, s.cin}, "points x Cin of filters");
  check_like(op, "features", features, filters, "filters");
  check_extents(op, extents, s.num_out, filters, "filters");
  s.num_edges = check_neighbors(op, neighbors_index, neighbors_importance, neighbors_row_splits, s.num_out, s.num_inp,
                                filters);
  check_grad(op, grad_output, s.num_out, s.cout, filters);
  return s;
}

void check_radius_search(const char* op, const at::Tensor& points, const at::Tensor& queries, double radius) {
  check_floating(op, "points", points);
  check_shape(op, "points", points, {-1, 3}, "points x 3");
  require_defined(op, "queries", queries);
  check_shape(op, "queries", queries, {-1, 3}, "queries x 3");
  check_like(op, "queries", queries, points, "points");
  if (!(radius > 0)) fail(op, "radius", "a positive number", std::to_string(radius));
  if (points.size(0) > std::numeric_limits<int32_t>::max())
    fail(op, "points", "fewer than 2^31 points (int32 indices)", std::to_string(points.size(0)));
}

int64_t check_transpose_neighbors(const char* op, const at::Tensor& neighbors_index,
                                  const at::Tensor& neighbors_row_splits, int64_t num_points) {
  require_defined(op, "neighbors_row_splits", neighbors_row_splits);
  if (neighbors_row_splits.dim() != 1 || neighbors_row_splits.size(0) < 1)
    fail(op, "neighbors_row_splits", "a 1-D tensor [number of query points + 1]", shape_of(neighbors_row_splits));
  if (num_points < 0) fail(op, "num_points", "a non-negative number", std::to_string(num_points));
  const int64_t rows = neighbors_row_splits.size(0) - 1;
  check_lists(op, neighbors_index, neighbors_row_splits, rows, num_points, neighbors_index);
  if (neighbors_index.scalar_type() == at::kInt && rows > std::numeric_limits<int32_t>::max())
    fail(op, "neighbors_index", "int64 for more than 2^31 - 1 query points (the transposed index holds them)",
         "int32 with " + std::to_string(rows) + " query points");
  return rows;
}

std::array<double, 3> check_query_points(const char* op, const at::Tensor& positions,
                                         c10::ArrayRef<double> voxel_size, int64_t stride) {
  check_floating(op, "positions", positions);
  check_shape(op, "positions", positions, {-1, 3}, "points x 3");
  if (voxel_size.size() != 3) fail(op, "voxel_size", "3 values (x, y, z)", std::to_string(voxel_size.size()));
  if (stride < 1) fail(op, "stride", "a positive integer", std::to_string(stride));
  std::array<double, 3> voxel{};
  std::ostringstream given;
  given << voxel_size;
  for (int a = 0; a < 3; ++a) {
    if (!(voxel_size[a] >= 0)) fail(op, "voxel_size", "non-negative values", given.str());
    voxel[a] = voxel_size[a] * double(stride);
  }
  if (!(voxel[0] > 0 || voxel[1] > 0 || voxel[2] > 0)) fail(op, "voxel_size", "at least one positive value", given.str());
  return voxel;
}

}  // namespace dmcf
