// Naive, vectorised LibTorch compositions of the dmcf operators, written from shared/reference/cconv.md.
// No per-edge C++ loops: every step is one tensor op over all edges.
#include "support/naive_ops.h"

#include <ATen/ATen.h>
#include <c10/util/Exception.h>

#include <cmath>

namespace dmcf::naive {

namespace {

enum class Interp { Linear, LinearBorder, Nearest };

Interp parse_interpolation(const std::string& s) {
  if (s == "linear") return Interp::Linear;
  if (s == "linear_border") return Interp::LinearBorder;
  if (s == "nearest_neighbor") return Interp::Nearest;
  TORCH_CHECK(false, "naive: unknown interpolation '", s, "'");
}

// (index [E, n] int64, weight [E, n]) of one axis of size S at grid coordinate c [E] (cconv.md 1.3). The
// formulas hold for S = 1 as they stand: both linear corners then lie on cell 0 or outside the grid.
struct Axis {
  at::Tensor index;
  at::Tensor weight;
};

Axis axis_corners(const at::Tensor& c, int64_t S, Interp interp) {
  const int64_t E = c.size(0);
  const double smax = static_cast<double>(S - 1);
  switch (interp) {
    case Interp::Nearest: {
      // Round half away from zero: c - trunc(c) is exact, so the tie test is exact too.
      const at::Tensor t = at::trunc(c);
      const at::Tensor f = c - t;
      at::Tensor r = t + f.ge(0.5).to(c.scalar_type()) - f.le(-0.5).to(c.scalar_type());
      r = r.clamp(0.0, smax);
      return {r.to(at::kLong).unsqueeze(1), at::ones({E, 1}, c.options())};
    }
    case Interp::Linear: {
      const at::Tensor i0 = at::trunc(c).clamp(0.0, smax);  // truncation, clamp to the edge
      const at::Tensor i1 = (i0 + 1.0).clamp_max(smax);
      const at::Tensor a = (c - i0).clamp(0.0, 1.0);
      return {at::stack({i0, i1}, 1).to(at::kLong), at::stack({1.0 - a, a}, 1)};
    }
    case Interp::LinearBorder:
    default: {
      const at::Tensor i0 = at::floor(c);
      const at::Tensor i1 = i0 + 1.0;
      const at::Tensor a = c - i0;
      const at::Tensor zero = at::zeros_like(a);
      // Corners outside [0, S-1] read zero padding: weight 0 (index clamped only to stay addressable).
      const at::Tensor w0 = at::where(i0.ge(0.0).logical_and(i0.le(smax)), 1.0 - a, zero);
      const at::Tensor w1 = at::where(i1.ge(0.0).logical_and(i1.le(smax)), a, zero);
      return {at::stack({i0.clamp(0.0, smax), i1.clamp(0.0, smax)}, 1).to(at::kLong), at::stack({w0, w1}, 1)};
    }
  }
}

// Replace zeros of a denominator so that the unselected branch of a where() stays finite.
at::Tensor safe_den(const at::Tensor& d) { return at::where(d.eq(0.0), at::ones_like(d), d); }

// The im2col matrix B [No, K*Cin] filled from the per-edge features and one mm with filters [K*Cin, Cout].
at::Tensor im2col_mm(const at::Tensor& filters, const Corners& corners, const at::Tensor& edge_coef,
                     const at::Tensor& rows, const at::Tensor& edge_features, int64_t num_out) {
  const int64_t K = filters.size(0) * filters.size(1) * filters.size(2);
  const int64_t Cin = filters.size(3), Cout = filters.size(4);
  const int64_t E = rows.size(0);
  const int64_t C = corners.cell.size(1);
  const at::Tensor flat_rows = (rows.unsqueeze(1) * K + corners.cell).reshape({E * C});
  const at::Tensor w = (corners.weight * edge_coef.unsqueeze(1)).to(edge_features.scalar_type());  // [E, C]
  const at::Tensor src = (w.unsqueeze(2) * edge_features.unsqueeze(1)).reshape({E * C, Cin});
  const at::Tensor B = at::zeros({num_out * K, Cin}, edge_features.options()).index_add(0, flat_rows, src);
  return at::mm(B.view({num_out, K * Cin}), filters.reshape({K * Cin, Cout}));
}

void check_filters(const at::Tensor& filters) {
  TORCH_CHECK(filters.dim() == 5, "naive: filters must be [D, H, W, Cin, Cout]");
}

}  // namespace

at::Tensor expand_extents(const at::Tensor& extents, int64_t n) {
  TORCH_CHECK(extents.dim() == 2 && (extents.size(1) == 1 || extents.size(1) == 3) &&
                  (extents.size(0) == 1 || extents.size(0) == n),
              "naive: extents must be [1,1], [1,3], [N,1] or [N,3]");
  return extents.expand({n, 3});
}

at::Tensor edge_rows(const at::Tensor& neighbors_row_splits) {
  const at::Tensor rs = neighbors_row_splits.to(at::kLong);
  const int64_t no = rs.size(0) - 1;
  const at::Tensor counts = rs.slice(0, 1, no + 1) - rs.slice(0, 0, no);
  return at::repeat_interleave(counts);
}

at::Tensor map_to_unit_cube(const at::Tensor& rel_pos, const at::Tensor& ext, const std::string& mapping) {
  if (mapping == "identity") return rel_pos / ext;
  const at::Tensor q = 2.0 * rel_pos / ext;
  if (mapping == "ball_to_cube_radial") {
    const at::Tensor linf = q.abs().amax({1}, /*keepdim=*/true);
    const at::Tensor l2 = q.pow(2).sum({1}, /*keepdim=*/true).sqrt();
    const at::Tensor u = 0.5 * q * (l2 / safe_den(linf));
    return at::where(linf.lt(1e-8), at::zeros_like(u), u);
  }
  TORCH_CHECK(mapping == "ball_to_cube_volume_preserving", "naive: unknown coordinate_mapping '", mapping, "'");
  const at::Tensor x = q.select(1, 0), y = q.select(1, 1), z = q.select(1, 2);
  // sphere -> cylinder
  const at::Tensor xy2 = x * x + y * y;
  const at::Tensor n2 = xy2 + z * z;
  const at::Tensor n = n2.sqrt();
  const at::Tensor cap = (1.25 * z * z).gt(xy2);  // the caps of the cylinder
  const at::Tensor s_cap = (3.0 * n / safe_den(n + z.abs())).sqrt();
  const at::Tensor s_side = n / safe_den(xy2.sqrt());
  const at::Tensor s = at::where(cap, s_cap, s_side);
  const at::Tensor tiny = n2.lt(1e-12);
  const at::Tensor zero = at::zeros_like(x);
  const at::Tensor x1 = at::where(tiny, zero, x * s);
  const at::Tensor y1 = at::where(tiny, zero, y * s);
  const at::Tensor z1 = at::where(tiny, zero, at::where(cap, at::copysign(n, z), z * 1.5));
  // cylinder -> cube
  const at::Tensor r2 = x1 * x1 + y1 * y1;
  const at::Tensor r = r2.sqrt();
  const double four_over_pi = 4.0 / 3.14159265358979323846;
  const at::Tensor xdom = y1.abs().le(x1.abs());
  const at::Tensor tx = at::copysign(r, x1);
  const at::Tensor ty = at::copysign(r, y1);
  const at::Tensor x_a = tx, y_a = tx * four_over_pi * at::atan(y1 / safe_den(x1));
  const at::Tensor x_b = ty * four_over_pi * at::atan(x1 / safe_den(y1)), y_b = ty;
  const at::Tensor small = r2.lt(1e-12);
  const at::Tensor x2 = at::where(small, zero, at::where(xdom, x_a, x_b));
  const at::Tensor y2 = at::where(small, zero, at::where(xdom, y_a, y_b));
  return 0.5 * at::stack({x2, y2, z1}, 1);
}

at::Tensor grid_coordinates(const at::Tensor& u, std::array<int64_t, 3> kernel_dhw, bool align_corners,
                            const at::Tensor& offset) {
  const int64_t size_xyz[3] = {kernel_dhw[2], kernel_dhw[1], kernel_dhw[0]};
  std::vector<at::Tensor> cs;
  for (int a = 0; a < 3; ++a) {
    const int64_t S = size_xyz[a];
    const at::Tensor ua = u.select(1, a);
    if (align_corners) {
      cs.push_back((ua + 0.5) * static_cast<double>(S - 1));
    } else {
      const double shift = static_cast<double>(S / 2) - (S % 2 == 0 ? 0.5 : 0.0);
      cs.push_back(ua * static_cast<double>(S) + offset.select(0, a).to(u.scalar_type()) + shift);
    }
  }
  return at::stack(cs, 1);
}

Corners filter_corners(const at::Tensor& rel_pos, const at::Tensor& ext, std::array<int64_t, 3> kernel_dhw,
                       bool align_corners, const at::Tensor& offset, const std::string& mapping,
                       const std::string& interpolation) {
  const Interp interp = parse_interpolation(interpolation);
  const int64_t E = rel_pos.size(0);
  const int64_t D = kernel_dhw[0], H = kernel_dhw[1], W = kernel_dhw[2];
  const at::Tensor u = map_to_unit_cube(rel_pos, ext, mapping);
  const at::Tensor c = grid_coordinates(u, kernel_dhw, align_corners, offset);
  const Axis ax = axis_corners(c.select(1, 0), W, interp);
  const Axis ay = axis_corners(c.select(1, 1), H, interp);
  const Axis az = axis_corners(c.select(1, 2), D, interp);
  const int64_t nx = ax.index.size(1), ny = ay.index.size(1), nz = az.index.size(1);
  // Corner order x fastest: [E, z, y, x].
  const at::Tensor cell = (az.index.view({E, nz, 1, 1}) * (H * W) + ay.index.view({E, 1, ny, 1}) * W +
                           ax.index.view({E, 1, 1, nx}))
                              .reshape({E, nz * ny * nx});
  const at::Tensor weight =
      (az.weight.view({E, nz, 1, 1}) * ay.weight.view({E, 1, ny, 1}) * ax.weight.view({E, 1, 1, nx}))
          .reshape({E, nz * ny * nx});
  return {cell, weight};
}

at::Tensor naive_cconv(const at::Tensor& filters, const at::Tensor& out_positions, const at::Tensor& extents,
                       const at::Tensor& offset, const at::Tensor& inp_positions, const at::Tensor& inp_features,
                       const at::Tensor& inp_importance, const at::Tensor& neighbors_index,
                       const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                       bool align_corners, const std::string& mapping, bool normalize,
                       const std::string& interpolation) {
  check_filters(filters);
  const int64_t No = out_positions.size(0);
  const at::Tensor idx = neighbors_index.to(at::kLong);
  const int64_t E = idx.size(0);
  const at::Tensor rows = edge_rows(neighbors_row_splits);
  TORCH_CHECK(rows.size(0) == E, "naive: neighbors_row_splits does not match neighbors_index");
  const at::Tensor outp = out_positions.detach(), inp = inp_positions.detach();
  const auto opts = inp.options();

  const at::Tensor rel = inp.index_select(0, idx) - outp.index_select(0, rows);
  const at::Tensor ext = expand_extents(extents.detach().to(inp.scalar_type()), No).index_select(0, rows);
  const Corners corners = filter_corners(rel, ext, {filters.size(0), filters.size(1), filters.size(2)},
                                         align_corners, offset.detach(), mapping, interpolation);

  const at::Tensor a =
      neighbors_importance.numel() > 0 ? neighbors_importance.detach().to(inp.scalar_type()) : at::ones({E}, opts);
  at::Tensor coef = a;
  if (inp_importance.numel() > 0) coef = coef * inp_importance.detach().to(inp.scalar_type()).index_select(0, idx);
  if (normalize) {
    const at::Tensor n = at::zeros({No}, opts).index_add(0, rows, a);
    const at::Tensor s = at::where(n.ne(0.0), 1.0 / safe_den(n), at::ones_like(n));
    coef = coef * s.index_select(0, rows);
  }
  return im2col_mm(filters, corners, coef, rows, inp_features.index_select(0, idx), No);
}

at::Tensor naive_ascc(const at::Tensor& filters, const at::Tensor& positions, const at::Tensor& extents,
                      const at::Tensor& features, const at::Tensor& neighbors_index,
                      const at::Tensor& neighbors_importance, const at::Tensor& neighbors_row_splits,
                      bool align_corners, const std::string& mapping, const std::string& interpolation) {
  check_filters(filters);
  const int64_t N = positions.size(0);
  const at::Tensor idx = neighbors_index.to(at::kLong);
  const int64_t E = idx.size(0);
  const at::Tensor rows = edge_rows(neighbors_row_splits);
  TORCH_CHECK(rows.size(0) == E, "naive: neighbors_row_splits does not match neighbors_index");
  const at::Tensor pos = positions.detach();
  const auto opts = pos.options();

  const at::Tensor rel = pos.index_select(0, idx) - pos.index_select(0, rows);  // x_j - x_i
  const at::Tensor ext = expand_extents(extents.detach().to(pos.scalar_type()), N).index_select(0, rows);
  const Corners corners = filter_corners(rel, ext, {filters.size(0), filters.size(1), filters.size(2)},
                                         align_corners, at::zeros({3}, opts), mapping, interpolation);
  const at::Tensor a =
      neighbors_importance.numel() > 0 ? neighbors_importance.detach().to(pos.scalar_type()) : at::ones({E}, opts);
  const at::Tensor pair = features.index_select(0, rows) + features.index_select(0, idx);  // f_i + f_j
  return im2col_mm(filters, corners, a, rows, pair, N);
}

Neighbors naive_radius_search(const at::Tensor& points, const at::Tensor& queries, double radius,
                              bool ignore_query_point) {
  const int64_t Nq = queries.size(0);
  const at::Tensor d = queries.unsqueeze(1) - points.unsqueeze(0);  // [Nq, Np, 3]
  const at::Tensor d2 = (d * d).sum(-1);
  at::Tensor mask = d2.le(radius * radius);
  if (ignore_query_point) mask = mask.logical_and(d.ne(0.0).any(-1));
  const at::Tensor nz = mask.nonzero();  // row-major: sorted by query, then by point index
  const at::Tensor q = nz.select(1, 0), j = nz.select(1, 1);
  const at::Tensor counts = at::bincount(q, c10::nullopt, Nq);
  const at::Tensor splits = at::cat({at::zeros({1}, counts.options()), counts.cumsum(0)}).to(at::kLong);
  return {j.contiguous(), splits, d2.masked_select(mask)};
}

at::Tensor naive_query_points(const at::Tensor& positions, const std::vector<double>& voxel_size, int64_t stride) {
  TORCH_CHECK(voxel_size.size() == 3 && stride >= 1, "naive: voxel_size must have 3 entries, stride >= 1");
  const auto dopts = positions.options().dtype(at::kDouble);
  if (positions.size(0) == 0) return at::zeros({0, 3}, positions.options());
  const at::Tensor p = positions.to(at::kDouble);
  const at::Tensor c = p.mean(0);
  std::vector<at::Tensor> lo, hi;
  std::vector<double> v(3);
  std::vector<std::vector<int64_t>> offsets_per_axis;
  for (int a = 0; a < 3; ++a) {
    v[a] = voxel_size[a] * static_cast<double>(stride);
    if (v[a] > 0.0) {
      const at::Tensor q = (p.select(1, a) - c[a]) / v[a];
      lo.push_back(at::floor(q - 0.1));
      hi.push_back(at::floor(q + 0.1));
      offsets_per_axis.push_back({0, 1});
    } else {  // not gridded
      lo.push_back(at::zeros({p.size(0)}, dopts));
      hi.push_back(at::zeros({p.size(0)}, dopts));
      offsets_per_axis.push_back({0});
    }
  }
  const at::Tensor cells = at::cat({at::stack(lo, 1), at::stack(hi, 1)}, 0).to(at::kLong);  // [2N, 3]
  std::vector<int64_t> off;
  for (int64_t oz : offsets_per_axis[2])
    for (int64_t oy : offsets_per_axis[1])
      for (int64_t ox : offsets_per_axis[0]) off.insert(off.end(), {ox, oy, oz});
  const int64_t M = static_cast<int64_t>(off.size()) / 3;
  const at::Tensor offsets = at::tensor(off, cells.options()).view({M, 3});
  const at::Tensor all = (cells.unsqueeze(1) + offsets.unsqueeze(0)).reshape({-1, 3});
  const at::Tensor uniq = std::get<0>(at::unique_dim(all, 0));
  const at::Tensor vt = at::tensor(v, dopts);
  return (uniq.to(at::kDouble) * vt + c).to(positions.scalar_type());
}

at::Tensor full_kernel_from_half(const at::Tensor& half) {
  TORCH_CHECK(half.dim() == 5, "naive: half kernel must be [D, H/2, W, Cin, Cout]");
  return at::cat({-at::flip(half, {0, 1, 2}), half}, 1);
}

at::Tensor window_poly6(const at::Tensor& q) { return (1.0 - q).pow(3).clamp(0.0, 1.0); }

at::Tensor window_peak(const at::Tensor& q) { return 1.0 - 2.0 * q.sqrt() + q; }

}  // namespace dmcf::naive
