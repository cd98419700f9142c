"""What a state array costs from Python at N = 10^6: sim.positions (one copy out of the engine)
beside numpy's own copy of an array of the same size.

    PYTHONPATH=build/python /usr/bin/python3 bench/python/arrays.py [N]
"""
import sys
import tempfile
import time

import numpy as np

import grainreel

n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
row = 1000
scene = f"""
version = 1
[particles]
count = {n}
[lattice]
row = {row}
[container]
width = {row * 1.01e-3 + 1e-3}
[relax]
duration = 0.0
[run]
duration = 1e-6
sample_interval = 0
"""
with tempfile.TemporaryDirectory() as folder:
    sim = grainreel.Simulation(grainreel.Scene.from_toml(scene, f"{folder}/big.toml"), output_dir=f"{folder}/out",
                               pictures=False)
    sim.relax()
    best = {}
    for name, call in [("sim.positions", lambda: sim.positions), ("sim.omega", lambda: sim.omega),
                       ("numpy copy, N x 2", lambda: np.copy(reference2)), ("numpy copy, N", lambda: np.copy(reference1))]:
        if name.startswith("numpy"):
            reference2 = np.zeros((n, 2))
            reference1 = np.zeros(n)
        times = []
        for _ in range(7):
            began = time.perf_counter()
            call()
            times.append(time.perf_counter() - began)
        best[name] = min(times)
    for name, t in best.items():
        print(f"{name:20} {t * 1e3:8.2f} ms  {t / n * 1e9:6.2f} ns per particle (best of 7, N = {n})")
