#!/usr/bin/env python3
"""The operator calls of a DMCF step on the bench lattice, one at a time: min of repeated calls, in ms.

    python3 benchmarks/kernels/bench_dmcf_ops.py [build/lib] [--side 48] [--threads 2] [--reps 20] [--precision float32]

Side 48 is the WaterRamps size (2,304 points), 123 about the WBC-SPH size (15k); scales 1-3 are DMCF's voxel
lattices of strides 2, 4, 8 over a jittered lattice of spacing 0.005 m, with the radii of configs/wbc_sph.yaml.
Uses Debian's python3-torch and the built libdmcf_ops.so. Timings are for comparing builds on one machine:
run the two side by side, alternating.
"""
import argparse
import ctypes
import time

import torch


def keep_freed_memory():
    """glibc's malloc as configure_compute sets it for every dmcf subcommand (src/runtime/compute.cpp): without
    it some processes mapped large outputs afresh on every call and paid their page faults (conv_corners
    15129 -> 15129: 5-11 ms against 0.5-0.7, ~1,000 more faults a call under perf stat)."""
    libc = ctypes.CDLL("libc.so.6")
    m_trim_threshold, m_top_pad, m_mmap_threshold = -1, -2, -3  # malloc.h
    libc.mallopt(m_mmap_threshold, 256 << 20)
    libc.mallopt(m_trim_threshold, 1 << 30)
    libc.mallopt(m_top_pad, 64 << 20)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("libdir", nargs="?", default="build/lib")
    ap.add_argument("--side", type=int, default=48)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--precision", choices=["float32", "bfloat16"], default="float32",
                    help="of the forward's dense products (dmcf::set_matmul_precision)")
    args = ap.parse_args()
    keep_freed_memory()
    torch.ops.load_library(args.libdir + "/libdmcf_ops.so")
    torch.set_num_threads(args.threads)
    d = torch.ops.dmcf
    d.set_matmul_precision(args.precision)
    torch.manual_seed(0)
    n, dx = args.side, 0.005
    grid = torch.stack(torch.meshgrid(torch.arange(float(n)), torch.arange(float(n)), indexing="ij"), -1)
    grid = grid.reshape(-1, 2) * dx
    grid = grid + (torch.rand_like(grid) - 0.5) * 0.2 * dx
    p0 = torch.cat([grid, torch.zeros(len(grid), 1)], 1).float()
    voxel = [dx, dx, 0.0]
    pts = [p0] + [d.query_points(p0, voxel, s) for s in (2, 4, 8)]
    radii = [0.01, 0.02, 0.04, 0.08]
    mapping, interp = "ball_to_cube_volume_preserving", "linear"
    none, offset = torch.ones(0), torch.zeros(3)

    calls = {}  # name -> callable, in insertion order
    for s, stride in zip((1, 2, 3), (2, 4, 8)):
        calls[f"query_points stride {stride}"] = lambda stride=stride: d.query_points(p0, voxel, stride)
    for a, b, cin, cout in [(0, 0, 32, 32), (0, 0, 24, 16), (0, 0, 11, 16), (0, 1, 32, 16), (0, 2, 32, 8),
                            (0, 3, 32, 4), (0, 3, 16, 4), (1, 0, 8, 32), (3, 0, 4, 32), (1, 1, 16, 16),
                            (1, 2, 16, 8)]:
        r = radii[max(a, b)]
        index, splits, d2 = d.radius_search(pts[a], pts[b], r, False, True)
        importance = torch.clamp((1 - d2 / (r * r)) ** 3, 0, 1)
        extents = torch.full((1, 1), 2 * r)
        cells, weights = d.conv_corners([1, 8, 8], pts[b], extents, offset, pts[a], none, index, importance, splits,
                                        True, mapping, False, interp)
        kernel = torch.randn(1, 8, 8, cin, cout) * 0.1
        feats = torch.randn(len(pts[a]), cin)
        pair = f"{len(pts[a])} -> {len(pts[b])}"
        calls.setdefault(f"radius_search {pair}", lambda a=a, b=b, r=r: d.radius_search(pts[a], pts[b], r, False, True))
        calls.setdefault(f"conv_corners {pair}", lambda b=b, a=a, e=extents, i=index, w=importance, s=splits:
                         d.conv_corners([1, 8, 8], pts[b], e, offset, pts[a], none, i, w, s, True, mapping, False,
                                        interp))
        if a < b:
            calls.setdefault(f"transpose_neighbors {pair}", lambda a=a, i=index, s=splits:
                             d.transpose_neighbors(i, s, len(pts[a])))
        calls[f"cconv {pair}, {cin} -> {cout}"] = (lambda k=kernel, b=b, e=extents, a=a, f=feats, i=index,
                                                   w=importance, s=splits, c=cells, cw=weights:
                                                   d.cconv(k, pts[b], e, offset, pts[a], f, none, i, w, s, True,
                                                           mapping, False, interp, c, cw))
    index, splits, d2 = d.radius_search(p0, p0, radii[0], True, True)
    peak = 1 - 2 * torch.sqrt(d2 / radii[0] ** 2) + d2 / radii[0] ** 2
    kernel, feats = torch.randn(1, 8, 8, 32, 2), torch.randn(len(p0), 32)
    calls[f"ascc {len(p0)}, 32 -> 2"] = lambda: d.ascc(kernel, p0, torch.full((1, 1), 2 * radii[0]), feats, index,
                                                       peak, splits, True, mapping, interp)

    print(f"| call ({len(p0)} points, {args.threads} threads) | ms (min of {args.reps}) |")
    print("|---|---|")
    total = 0.0
    with torch.no_grad():
        for name, fn in calls.items():
            best = float("inf")
            for _ in range(args.reps):
                t0 = time.perf_counter()
                fn()
                best = min(best, time.perf_counter() - t0)
            total += best
            print(f"| {name} | {best * 1e3:.3f} |")
    print(f"| sum | {total * 1e3:.2f} |")


if __name__ == "__main__":
    main()
