"""dmcf export from Python: Debian's torch 1.13 loads an exported model after loading the operator library,
and its step equals the native C++ step (written by export_case) within 1e-5 relative; float64 inputs give
the same step in float64 (and a module moved to float64 computes in float64), and inputs that are not
floating point fail with one message naming them.

    /usr/bin/python3 test_export.py path/to/libdmcf_ops.so path/to/export_case
"""
import os
import struct
import subprocess
import sys
import tempfile

import torch

TOLERANCE = 1e-5


def read_tensors(path):
    """The raw tensor list of tests/export/raw_tensors.h: int64 ndim, int64 sizes, float32 values."""
    with open(path, "rb") as f:
        data = f.read()
    tensors, at = [], 0
    while at < len(data):
        (ndim,) = struct.unpack_from("<q", data, at)
        sizes = struct.unpack_from("<%dq" % ndim, data, at + 8)
        at += 8 + 8 * ndim
        count = 1
        for s in sizes:
            count *= s
        values = struct.unpack_from("<%df" % count, data, at)
        at += 4 * count
        tensors.append(torch.tensor(values, dtype=torch.float32).reshape(sizes))
    return tensors


def relative(a, b):
    return float((a - b).abs().max() / b.abs().max())


def check_dtypes(model, inputs, pos32):
    """What goes wrong with other input dtypes (empty when nothing does)."""
    failures = []
    with torch.no_grad():
        pos64, vel64 = model(*[t.double() for t in inputs])
        if pos64.dtype != torch.float64 or vel64.dtype != torch.float64:
            failures.append("float64 inputs gave %s, %s outputs" % (pos64.dtype, vel64.dtype))
        if not torch.equal(pos64, pos32.double()):
            failures.append("float64 inputs: positions differ from the float32 step by %.3g" %
                            float((pos64 - pos32.double()).abs().max()))
        model.double()
        pos_d, _ = model(*[t.double() for t in inputs])
        model.float()
        if relative(pos_d - inputs[0].double(), pos32.double() - inputs[0].double()) > 1e-4:
            failures.append("the float64 module's step differs from the float32 one")
        try:
            model(inputs[0].long(), *inputs[1:])
            failures.append("integer positions were accepted")
        except Exception as e:  # torch.jit.Error
            if "expected floating-point tensors" not in str(e).strip().splitlines()[-1]:
                failures.append("integer positions: %s" % str(e).strip().splitlines()[-1])
    return failures


def main(ops_library, export_case):
    torch.ops.load_library(ops_library)
    torch.set_num_threads(2)
    failures = []
    with tempfile.TemporaryDirectory(prefix="dmcf-export-py-") as tmp:
        subprocess.run([export_case, tmp], check=True)
        cases = sorted(os.listdir(tmp))
        if not cases:
            failures.append("export_case wrote no cases")
        for name in cases:
            case = os.path.join(tmp, name)
            model = torch.jit.load(os.path.join(case, "model.pt"))
            inputs = read_tensors(os.path.join(case, "inputs.bin"))
            native = read_tensors(os.path.join(case, "native.bin"))
            model.eval()
            with torch.no_grad():
                pos, vel = model(*inputs)
            errors = {
                "positions": relative(pos, native[0]),
                "velocities": relative(vel, native[1]),
                "displacement": relative(pos - inputs[0], native[0] - inputs[0]),
            }
            print("%-24s N=%-4d Nb=%-5d dim=%d  %s" % (
                name, inputs[0].shape[0], inputs[2].shape[0], model.dim,
                "  ".join("%s %.2e" % kv for kv in errors.items())))
            failures += ["%s: %s differ by %.3g relative" % (name, k, e) for k, e in errors.items() if e > TOLERANCE]
            failures += ["%s: %s" % (name, f) for f in check_dtypes(model, inputs, pos)]
            if model.training:
                failures.append("%s: eval() left the module in training mode" % name)
    for f in failures:
        print("FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: test_export.py LIBDMCF_OPS EXPORT_CASE")
    sys.exit(main(sys.argv[1], sys.argv[2]))
