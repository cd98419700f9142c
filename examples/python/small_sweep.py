"""A small parameter study from Python: the pile's fall (its lowest surface, z_bottom) at three
restitutions, each a Simulation of its own, plotted with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/small_sweep.py [DURATION] [OUT]
"""
import pathlib
import sys

import grainreel

here = pathlib.Path(__file__).resolve().parent
duration = float(sys.argv[1]) if len(sys.argv) > 1 else 0.05
out = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else pathlib.Path("out/python-sweep")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(5, 4))
for restitution in (0.7, 0.8, 0.9):
    scene = grainreel.Scene.load(here.parent / "paper" / "fig1b.toml",
                                 overrides={"run.duration": duration, "material.particle.restitution": restitution})
    sim = grainreel.Simulation(scene, output_dir=out / f"e{restitution}", pictures=False)
    sim.run()
    series = sim.time_series()
    ax.plot(series["t"], series["z_bottom"] * 1e3, label=f"restitution {restitution}")
ax.set_xlabel("t (s)")
ax.set_ylabel("z_bottom (mm)")
ax.legend()
out.mkdir(parents=True, exist_ok=True)
fig.savefig(out / "sweep.png", dpi=100)
print(out / "sweep.png")
