#!/usr/bin/python3
"""Python interop of libdmcf_ops.so: torch.ops.dmcf.* with the schema argument names and defaults.

Usage: test_python_ops.py /path/to/libdmcf_ops.so   (exit status 0 on success)
The numeric references below are small loops written from shared/reference/cconv.md.
"""
import itertools
import math
import sys

import numpy as np
import torch

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)
    else:
        print("ok:  ", what)


def close(a, b, tol):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        return False
    if a.size == 0:
        return True
    scale = max(np.abs(b).max(), 1e-30)
    return np.abs(a - b).max() <= tol * scale


# ---- references (loops over edges, cconv.md 1.1-1.4) ---------------------------------------------------
def map_radial(p, e):
    q = 2.0 * p / e
    linf = np.abs(q).max()
    if linf < 1e-8:
        return np.zeros(3)
    return 0.5 * q * np.linalg.norm(q) / linf


def map_volume_preserving(p, e):
    x, y, z = 2.0 * p / e
    n2 = x * x + y * y + z * z
    if n2 < 1e-12:
        return np.zeros(3)
    n = math.sqrt(n2)
    if 1.25 * z * z > x * x + y * y:  # sphere -> cylinder
        s = math.sqrt(3 * n / (n + abs(z)))
        x, y, z = x * s, y * s, math.copysign(n, z)
    else:
        s = n / math.sqrt(x * x + y * y)
        x, y, z = x * s, y * s, z * 1.5
    r2 = x * x + y * y  # cylinder -> cube
    if r2 < 1e-12:
        x = y = 0.0
    else:
        r = math.sqrt(r2)
        if abs(y) <= abs(x):
            t = math.copysign(r, x)
            x, y = t, t * (4 / math.pi) * math.atan(y / x)
        else:
            t = math.copysign(r, y)
            x, y = t * (4 / math.pi) * math.atan(x / y), t
    return 0.5 * np.array([x, y, z])


MAPPINGS = {"ball_to_cube_radial": map_radial, "ball_to_cube_volume_preserving": map_volume_preserving,
            "identity": lambda p, e: p / e}


def axis_corners(c, s, interp):  # s == 1 included: the linear corners then lie on cell 0 or outside the grid
    if interp == "nearest_neighbor":
        i = int(math.floor(abs(c) + 0.5)) * (1 if c >= 0 else -1)  # half away from zero
        return [(min(max(i, 0), s - 1), 1.0)]
    if interp == "linear":
        i0 = min(max(int(c), 0), s - 1)
        i1 = min(i0 + 1, s - 1)
        a = min(max(c - i0, 0.0), 1.0)
        return [(i0, 1.0 - a), (i1, a)]
    i0 = math.floor(c)
    a = c - i0
    out = []
    for i, w in ((i0, 1.0 - a), (i0 + 1, a)):
        if 0 <= i <= s - 1:
            out.append((i, w))
    return out


def cconv_loop(filters, outp, ext, offset, inp, feats, index, splits, align, mapping, interp, normalize=False):
    D, H, W, cin, cout = filters.shape
    size = (W, H, D)
    out = np.zeros((outp.shape[0], cout))
    for o in range(outp.shape[0]):
        e = ext[o] if ext.shape[0] > 1 else ext[0]
        e = np.broadcast_to(e, (3,))
        acc = np.zeros(cout)
        n = 0.0
        for k in range(splits[o], splits[o + 1]):
            i = index[k]
            p = inp[i] - outp[o]
            u = MAPPINGS[mapping](p, e)
            corners = []
            for ax in range(3):
                s = size[ax]
                if align:
                    c = (u[ax] + 0.5) * (s - 1)
                else:
                    c = u[ax] * s + offset[ax] + s // 2 - (0.5 if s % 2 == 0 else 0.0)
                corners.append(axis_corners(c, s, interp))
            for (iz, wz), (iy, wy), (ix, wx) in itertools.product(corners[2], corners[1], corners[0]):
                acc += wx * wy * wz * feats[i] @ filters[iz, iy, ix]
            n += 1.0
        out[o] = acc / n if (normalize and n != 0) else acc
    return out


def brute_force(points, queries, radius, ignore):
    index, splits, dist = [], [0], []
    for q in queries:
        for j, p in enumerate(points):
            d2 = float(((p - q) ** 2).sum())
            if d2 <= radius * radius and not (ignore and np.all(p == q)):
                index.append(j)
                dist.append(d2)
        splits.append(len(index))
    return np.array(index, dtype=np.int64), np.array(splits, dtype=np.int64), np.array(dist)


def main():
    torch.ops.load_library(sys.argv[1])
    ops = torch.ops.dmcf
    rng = np.random.default_rng(5)
    torch.manual_seed(5)

    # ---- schemas: argument names and defaults -----------------------------------------------------------
    def schema(name):
        return torch._C._jit_get_schemas_for_operator("dmcf::" + name)[0]

    expect = {
        "cconv": ["filters", "out_positions", "extents", "offset", "inp_positions", "inp_features",
                  "inp_importance", "neighbors_index", "neighbors_importance", "neighbors_row_splits",
                  "align_corners", "coordinate_mapping", "normalize", "interpolation", "corner_cells",
                  "corner_weights"],
        "conv_corners": ["kernel_size", "out_positions", "extents", "offset", "inp_positions", "inp_importance",
                         "neighbors_index", "neighbors_importance", "neighbors_row_splits", "align_corners",
                         "coordinate_mapping", "normalize", "interpolation"],
        "ascc": ["filters", "positions", "extents", "features", "neighbors_index", "neighbors_importance",
                 "neighbors_row_splits", "align_corners", "coordinate_mapping", "interpolation"],
        "radius_search": ["points", "queries", "radius", "ignore_query_point", "return_distances"],
        "transpose_neighbors": ["neighbors_index", "neighbors_row_splits", "num_points"],
        "query_points": ["positions", "voxel_size", "stride"],
    }
    for name, args in expect.items():
        s = schema(name)
        check([a.name for a in s.arguments] == args, f"{name} argument names {[a.name for a in s.arguments]}")
    defaults = {a.name: a.default_value for a in schema("cconv").arguments}
    check(defaults["align_corners"] is False and defaults["coordinate_mapping"] == "ball_to_cube_radial"
          and defaults["normalize"] is False and defaults["interpolation"] == "linear", f"cconv defaults {defaults}")
    defaults = {a.name: a.default_value for a in schema("ascc").arguments}
    check(defaults["align_corners"] is True and defaults["coordinate_mapping"] == "ball_to_cube_volume_preserving"
          and defaults["interpolation"] == "linear", f"ascc defaults {defaults}")
    defaults = {a.name: a.default_value for a in schema("radius_search").arguments}
    check(defaults["ignore_query_point"] is False and defaults["return_distances"] is True,
          f"radius_search defaults {defaults}")

    # ---- radius_search -----------------------------------------------------------------------------------
    pts = torch.rand(40, 3)
    qs = torch.rand(15, 3)
    idx, splits, dist = ops.radius_search(points=pts, queries=qs, radius=0.3)
    ri, rs, rd = brute_force(pts.numpy(), qs.numpy(), 0.3, False)
    check(idx.dtype == torch.int32 and splits.dtype == torch.int64, "radius_search dtypes int32 / int64")
    check(np.array_equal(splits.numpy(), rs) and np.array_equal(idx.numpy(), ri), "radius_search lists")
    check(close(dist.numpy(), rd, 1e-5), "radius_search squared distances")
    idx2, splits2, _ = ops.radius_search(pts, pts, 0.3, ignore_query_point=True)
    ri2, rs2, _ = brute_force(pts.numpy(), pts.numpy(), 0.3, True)
    check(np.array_equal(splits2.numpy(), rs2) and np.array_equal(idx2.numpy(), ri2),
          "radius_search ignore_query_point")
    # transpose_neighbors: the lists of the swapped search, the distances following through edge_of
    t_idx, t_splits, edge_of = ops.transpose_neighbors(idx, splits, num_points=pts.shape[0])
    ti, ts, td = brute_force(qs.numpy(), pts.numpy(), 0.3, False)
    check(t_idx.dtype == torch.int32 and edge_of.dtype == torch.int64, "transpose_neighbors dtypes int32 / int64")
    check(np.array_equal(t_splits.numpy(), ts) and np.array_equal(t_idx.numpy(), ti), "transpose_neighbors lists")
    check(close(dist.index_select(0, edge_of).numpy(), td, 1e-5), "transpose_neighbors edge_of")

    # ---- cconv: defaults, one numeric case, autograd -----------------------------------------------------
    filters = torch.randn(3, 4, 4, 2, 5, dtype=torch.float64)
    inp = torch.rand(30, 3, dtype=torch.float64)
    outp = torch.rand(12, 3, dtype=torch.float64)
    feats = torch.randn(30, 2, dtype=torch.float64)
    ext = torch.tensor([[0.6]], dtype=torch.float64)
    offset = torch.tensor([0.1, -0.2, 0.3], dtype=torch.float64)
    ni, ns, _ = brute_force(inp.numpy(), outp.numpy(), 0.35, False)
    nidx = torch.from_numpy(ni).to(torch.int32)
    nsplits = torch.from_numpy(ns)
    empty = torch.empty(0, dtype=torch.float64)
    got = ops.cconv(filters=filters, out_positions=outp, extents=ext, offset=offset, inp_positions=inp,
                    inp_features=feats, inp_importance=empty, neighbors_index=nidx, neighbors_importance=empty,
                    neighbors_row_splits=nsplits)
    check(tuple(got.shape) == (12, 5) and got.dtype == torch.float64, f"cconv shape {tuple(got.shape)}")
    explicit = ops.cconv(filters, outp, ext, offset, inp, feats, empty, nidx, empty, nsplits, False,
                         "ball_to_cube_radial", False, "linear")
    check(torch.equal(got, explicit), "cconv defaults equal the explicit default values")
    want = cconv_loop(filters.numpy(), outp.numpy(), ext.numpy(), offset.numpy(), inp.numpy(), feats.numpy(),
                      ni, ns, False, "ball_to_cube_radial", "linear")
    check(close(got.numpy(), want, 1e-12), "cconv ball_to_cube_radial / linear against a numpy loop")
    got = ops.cconv(filters, outp, ext, offset, inp, feats, empty, nidx, empty, nsplits, align_corners=True,
                    coordinate_mapping="ball_to_cube_volume_preserving", interpolation="linear")
    want = cconv_loop(filters.numpy(), outp.numpy(), ext.numpy(), offset.numpy(), inp.numpy(), feats.numpy(),
                      ni, ns, True, "ball_to_cube_volume_preserving", "linear")
    check(close(got.numpy(), want, 1e-12), "cconv ball_to_cube_volume_preserving / linear / align_corners")
    for interp in ("linear_border", "nearest_neighbor"):
        for align in (False, True):
            got = ops.cconv(filters, outp, ext, offset, inp, feats, empty, nidx, empty, nsplits,
                            align_corners=align, coordinate_mapping="identity", normalize=True,
                            interpolation=interp)
            want = cconv_loop(filters.numpy(), outp.numpy(), ext.numpy(), offset.numpy(), inp.numpy(),
                              feats.numpy(), ni, ns, align, "identity", interp, normalize=True)
            check(close(got.numpy(), want, 1e-12), f"cconv identity / {interp} align_corners={align} normalize")
    # Kernel axes of size 1 on 3D points: there linear_border's zero border leaves cell 0 the weight 1 - |c|.
    for shape in ((1, 4, 4), (4, 1, 4), (4, 4, 1), (1, 1, 4)):
        w1 = torch.randn(*shape, 2, 5, dtype=torch.float64)
        for mapping in MAPPINGS:
            got = ops.cconv(w1, outp, ext, offset, inp, feats, empty, nidx, empty, nsplits, align_corners=False,
                            coordinate_mapping=mapping, interpolation="linear_border")
            want = cconv_loop(w1.numpy(), outp.numpy(), ext.numpy(), offset.numpy(), inp.numpy(), feats.numpy(),
                              ni, ns, False, mapping, "linear_border")
            check(close(got.numpy(), want, 1e-12), f"cconv kernel {list(shape)} {mapping} / linear_border")
    # Corners computed once and handed to cconv change nothing.
    cells, weights = ops.conv_corners(list(filters.shape[:3]), outp, ext, offset, inp, empty, nidx, empty, nsplits,
                                      align_corners=True, coordinate_mapping="ball_to_cube_volume_preserving")
    check(cells.dtype == torch.int32 and tuple(cells.shape) == (nidx.numel(), 8) and weights.shape == cells.shape,
          f"conv_corners shapes {tuple(cells.shape)} {tuple(weights.shape)}")
    plain = ops.cconv(filters, outp, ext, offset, inp, feats, empty, nidx, empty, nsplits, align_corners=True,
                      coordinate_mapping="ball_to_cube_volume_preserving")
    given = ops.cconv(filters, outp, ext, offset, inp, feats, empty, nidx, empty, nsplits, align_corners=True,
                      coordinate_mapping="ball_to_cube_volume_preserving", corner_cells=cells, corner_weights=weights)
    check(torch.equal(plain, given), "cconv with the corners of conv_corners equals cconv")

    w = filters.clone().requires_grad_(True)
    f = feats.clone().requires_grad_(True)
    fn = lambda w_, f_: ops.cconv(w_, outp, ext, offset, inp, f_, empty, nidx, empty, nsplits, False,
                                  "ball_to_cube_volume_preserving", False, "linear")
    try:
        ok = torch.autograd.gradcheck(fn, (w, f), eps=1e-6, atol=1e-8, rtol=1e-6)
    except Exception as e:  # gradcheck raises on mismatch
        print(e)
        ok = False
    check(ok, "cconv gradcheck (features and filters)")

    # Double backward: the gradients are bilinear in (output gradient, filters) and (output gradient, features),
    # and differentiate through the same operators again.
    def gradgrad(fn, inputs, what):
        try:
            ok = torch.autograd.gradgradcheck(fn, inputs, eps=1e-6, atol=1e-8, rtol=1e-6)
        except Exception as e:  # gradgradcheck raises on mismatch
            print(e)
            ok = False
        check(ok, what)

    w2 = torch.randn(2, 2, 3, 2, 3, dtype=torch.float64, requires_grad=True)
    for mapping, interp, align, normalize in (("ball_to_cube_volume_preserving", "linear", False, True),
                                              ("ball_to_cube_radial", "linear_border", False, False),
                                              ("identity", "nearest_neighbor", True, False)):
        gradgrad(lambda w_, f_, m=mapping, i=interp, a=align, n=normalize: ops.cconv(
            w_, outp, ext, offset, inp, f_, empty, nidx, empty, nsplits, a, m, n, i), (w2, f),
            f"cconv gradgradcheck {mapping} / {interp} align_corners={align} normalize={normalize}")

    # ---- ascc: defaults, numeric case, momentum -----------------------------------------------------------
    pos = torch.rand(25, 3, dtype=torch.float64)
    pos[:, 2] = 0
    af = torch.randn(25, 3, dtype=torch.float64)
    half = torch.randn(1, 4, 8, 3, 2, dtype=torch.float64)
    full = torch.cat([-torch.flip(half, [0, 1, 2]), half], 1)
    ai, asp, ad = brute_force(pos.numpy(), pos.numpy(), 0.25, True)
    aidx = torch.from_numpy(ai).to(torch.int32)
    asplits = torch.from_numpy(asp)
    win = torch.from_numpy(1.0 - 2.0 * np.sqrt(ad / 0.25 ** 2) + ad / 0.25 ** 2)
    aext = torch.tensor([[0.5]], dtype=torch.float64)
    out = ops.ascc(filters=full, positions=pos, extents=aext, features=af, neighbors_index=aidx,
                   neighbors_importance=win, neighbors_row_splits=asplits)
    check(tuple(out.shape) == (25, 2), f"ascc shape {tuple(out.shape)}")
    explicit = ops.ascc(full, pos, aext, af, aidx, win, asplits, True, "ball_to_cube_volume_preserving", "linear")
    check(torch.equal(out, explicit), "ascc defaults equal the explicit default values")
    ratio = (out.sum(0).abs() / out.abs().sum(0)).max().item()
    check(ratio <= 1e-12, f"ascc momentum |sum out| / sum |out| = {ratio:.3g}")
    # identity / nearest against a loop: out_i = sum_j a_ij K(x_j - x_i)^T (f_i + f_j)
    out = ops.ascc(full, pos, aext, af, aidx, win, asplits, align_corners=True, coordinate_mapping="identity",
                   interpolation="nearest_neighbor")
    want = np.zeros((25, 2))
    P, A, K = pos.numpy(), af.numpy(), full.numpy()
    for i in range(25):
        for k in range(asp[i], asp[i + 1]):
            j = ai[k]
            u = (P[j] - P[i]) / 0.5
            cell = []
            for ax, s in enumerate((8, 8, 1)):
                cell.append(axis_corners((u[ax] + 0.5) * (s - 1), s, "nearest_neighbor")[0][0])
            want[i] += win[k].item() * (A[i] + A[j]) @ K[cell[2], cell[1], cell[0]]
    check(close(out.numpy(), want, 1e-12), "ascc identity / nearest_neighbor against a numpy loop")
    # Gradients and double backward
    hw = half[:, :2].clone().requires_grad_(True)  # a smaller kernel: [1, 4, 8] full
    fa = af.clone().requires_grad_(True)
    for interp, align in (("linear", True), ("linear_border", False)):
        fn = lambda h_, f_, i=interp, a=align: ops.ascc(torch.cat([-torch.flip(h_, [0, 1, 2]), h_], 1), pos, aext, f_,
                                                        aidx, win, asplits, a, "ball_to_cube_volume_preserving", i)
        try:
            ok = torch.autograd.gradcheck(fn, (hw, fa), eps=1e-6, atol=1e-8, rtol=1e-6)
        except Exception as e:
            print(e)
            ok = False
        check(ok, f"ascc gradcheck {interp} align_corners={align}")
        gradgrad(fn, (hw, fa), f"ascc gradgradcheck {interp} align_corners={align}")

    # ---- query_points --------------------------------------------------------------------------------------
    qp_pos = torch.rand(30, 3)
    q = ops.query_points(positions=qp_pos, voxel_size=[0.05, 0.05, 0.0], stride=2)
    check(q.dim() == 2 and q.shape[1] == 3 and q.dtype == torch.float32, f"query_points shape {tuple(q.shape)}")
    c = qp_pos.double().mean(0).numpy()
    v = np.array([0.1, 0.1, 0.0])
    cells = set()
    for p in qp_pos.double().numpy():
        t = (p[:2] - c[:2]) / v[:2]
        for base in (np.floor(t - 0.1), np.floor(t + 0.1)):
            for off in itertools.product((0, 1), repeat=2):
                cells.add((int(base[0] + off[0]), int(base[1] + off[1])))
    got_cells = set()
    qd = q.double().numpy()
    for row in qd:
        got_cells.add((int(round((row[0] - c[0]) / v[0])), int(round((row[1] - c[1]) / v[1]))))
    check(got_cells == cells and len(got_cells) == q.shape[0], "query_points lattice cells (deduplicated)")
    check(np.abs(qd[:, 2] - c[2]).max() <= 1e-6, "query_points: the ungridded axis sits at the mean")

    # The product precision: float32 by default; bfloat16 either takes effect or is refused with the reason.
    d = torch.ops.dmcf
    check(d.matmul_precision() == "float32", "matmul_precision defaults to float32")
    try:
        d.set_matmul_precision("bfloat16")
        check(d.matmul_precision() == "bfloat16", "set_matmul_precision('bfloat16') takes effect")
        d.set_matmul_precision("float32")
    except RuntimeError as e:
        check("AVX512-BF16" in str(e), "set_matmul_precision('bfloat16') refused for the ISA")
    check(d.matmul_precision() == "float32", "set_matmul_precision('float32') restores float32")

    if failures:
        print(f"{len(failures)} check(s) failed")
        return 1
    print("all python interop checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
