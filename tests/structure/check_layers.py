#!/usr/bin/env python3
"""The layering of src/: every #include "FOLDER/..." of a file in src/X names X itself or a folder of a lower
layer, and no file of kernels/ or src/ is longer than MAX_LINES. Prints one line per violation and exits 1.

    check_layers.py [REPO_ROOT]
"""
import pathlib
import re
import sys

# Lowest first; a folder may include its own layer's files only from itself.
LAYERS = [
    ["output"],                                # atomic outputs, progress
    ["runtime", "metrics", "data", "modules"],  # devices; metrics; data sets and rollout files; torch modules
    ["models", "render"],                      # the networks; pictures of rollouts
    ["config"],                                # configs, which hold the models' options
    ["model_file", "scene"],                   # models from configs and files; trajectories as tensors
    ["export", "sph"],                         # TorchScript export; the SPH data generator
    ["train", "eval"],                         # the trainer; rollouts and evaluation
    ["cli"],                                   # the dmcf program
]
MAX_LINES = 700
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_0-9]+)/', re.M)
SOURCES = (".h", ".cpp", ".cu", ".cuh")


def main(root):
    rank = {folder: k for k, layer in enumerate(LAYERS) for folder in layer}
    problems = []
    src = root / "src"
    folders = sorted(p.name for p in src.iterdir() if p.is_dir())
    for folder in folders:
        if folder not in rank:
            problems.append(f"src/{folder}: not in a layer of {sys.argv[0]}")
    for path in sorted(src.rglob("*")):
        if path.suffix not in SOURCES:
            continue
        folder = path.relative_to(src).parts[0]
        for target in INCLUDE.findall(path.read_text()):
            if target == folder or target == "dmcf" or target not in rank or folder not in rank:
                continue
            if rank[target] >= rank[folder]:
                problems.append(f"{path.relative_to(root)}: includes {target}/, which is not below {folder}/")
    for top in ("src", "kernels"):
        for path in sorted((root / top).rglob("*")):
            if path.suffix in SOURCES:
                lines = path.read_text().count("\n")
                if lines > MAX_LINES:
                    problems.append(f"{path.relative_to(root)}: {lines} lines, more than {MAX_LINES}")
            if path.suffix in SOURCES and top == "kernels":
                for target in INCLUDE.findall(path.read_text()):
                    if target in rank:
                        problems.append(f"{path.relative_to(root)}: the operator library includes src/{target}/")
    for p in problems:
        print(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2])))
