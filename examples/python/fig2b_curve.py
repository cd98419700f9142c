"""The paper's Fig. 2(b) from Python: the height z of particles #371, #390, #409 and #428 against
time in the falling pile of scene (b), with the free fall -g t^2/2 beside them.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/fig2b_curve.py [DURATION] [OUT]
"""
import pathlib
import sys

import numpy as np

import grainreel

here = pathlib.Path(__file__).resolve().parent
duration = float(sys.argv[1]) if len(sys.argv) > 1 else 0.1
out = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else pathlib.Path("out/python-fig2b")
chosen = [371, 390, 409, 428]

scene = grainreel.Scene.load(here.parent / "paper" / "fig1b.toml", overrides={"run.duration": duration})
sim = grainreel.Simulation(scene, output_dir=out, pictures=False)
sim.relax()
start = sim.positions[np.array(chosen) - 1, 1]
times, heights = [], []
for t in np.linspace(0.0, duration, 41)[1:]:
    sim.run_until(t)
    times.append(sim.time)
    heights.append(sim.positions[np.array(chosen) - 1, 1] - start)
sim.run()
heights = np.array(heights)

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(5, 4))
for k, number in enumerate(chosen):
    ax.plot(times, heights[:, k] * 1e3, label=f"#{number}")
t = np.array(times)
ax.plot(t, -0.5 * 9.81 * t**2 * 1e3, "k--", label="free fall")
ax.set_xlabel("t (s)")
ax.set_ylabel("z - z(0) (mm)")
ax.legend()
fig.savefig(out / "fig2b_python.png", dpi=100)
print(f"{out / 'fig2b_python.png'}: {len(times)} points; {sim.counts['collisions']} collisions")
