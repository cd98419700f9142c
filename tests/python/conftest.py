"""Shared fixtures: the grainreel binary and a small falling pile run through it."""
import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]


def binary():
    path = os.environ.get("GRAINREEL_BINARY")
    if not path:
        pytest.fail("GRAINREEL_BINARY is not set: run these tests through ctest")
    return path


# A reduced falling pile (120 particles, 10 ms): every trajectory format at the dump times.
SMALL_SCENE = """
version = 1
name = "small"
seed = 3
[particles]
count = 120
[lattice]
row = 12
[container]
width = 12.2e-3
[relax]
duration = 0.005
[run]
duration = 0.01
sample_interval = 1e-3
dump_interval = 2e-3
dump_times = [0.0]
[[snapshots]]
name = "strip"
times = [0.01]
panel_width = 32
height = 64
"""


def run_scene(folder, text, *extra):
    scene = folder / "scene.toml"
    scene.write_text(text)
    out = folder / "out"
    subprocess.run([binary(), "run", str(scene), "-o", str(out), "--quiet", *extra], check=True)
    return out


def read_dump(path):
    """A state dump as a dict of numpy columns (id, x, z, vx, vz, omega, d)."""
    with open(path) as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}


def dumps(out):
    """Every state dump of a run: {t: columns}."""
    return {float(p.name[len("state_t"):-len(".csv")]): read_dump(p) for p in out.glob("state_t*.csv")}
