"""``biped export``: parses its options and calls :mod:`training.rl.export`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from training.rl.export import export_onnx
from training.rl.onnx_policy import PREFIX


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--model",
        type=Path,
        required=True,
        help="a run directory (its best/, else final/) or a model directory (model.zip)",
    )
    parser.add_argument("--onnx", type=Path, required=True, help="the ONNX file to write")


def run(args: argparse.Namespace) -> int:
    result = export_onnx(args.model, args.onnx)
    meta = result.metadata
    structure = json.loads(meta[PREFIX + "observation_structure"])
    groups = ", ".join(f"{name} [{a}, {b})" for name, (a, b) in structure.items())
    print(f"exported {result.source} -> {result.path} ({result.path.stat().st_size:,} bytes)")
    print(f"  mode {meta[PREFIX + 'mode']}; observation ({meta[PREFIX + 'observation_size']},):")
    print(f"    {groups}")
    print(
        f"  action ({meta[PREFIX + 'action_size']},) in [-1, 1], groups "
        f"{meta[PREFIX + 'action_structure']}; one foot unit {meta[PREFIX + 'residual']}"
    )
    print(f"  normalisation {meta[PREFIX + 'normalisation']}; commit {meta[PREFIX + 'commit']}")
    print(
        f"  onnxruntime vs torch on {result.checked} observations from the observation box: "
        f"max |difference| {result.max_abs_difference:.2e}"
    )
    return 0
