"""What trajectories and the Python module cost on the paper's Fig. 1(b) scene (no pictures).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench.py [--repeats 5] [--binary build/bin/grainreel]

Prints the median CPU seconds (user + system of the grainreel process, or of a fresh Python
process for the module's runs, its start and numpy's import included) and wall seconds of each case over the repeats, the cases
interleaved so that the host's drift hits them alike, and each case's ratio to the plain CLI
run. CPU seconds are the measure on a shared host, where wall time is mostly waiting for a core.
Reports, asserts nothing.
"""
import argparse
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENE = ROOT / "examples" / "paper" / "fig1b.toml"


def cpu(who):
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def cli(binary, scene, out):
    began, cpu0 = time.perf_counter(), cpu(resource.RUSAGE_CHILDREN)
    subprocess.run([binary, "run", str(scene), "-o", str(out), "--no-movies", "--quiet"], check=True)
    return cpu(resource.RUSAGE_CHILDREN) - cpu0, time.perf_counter() - began


def python(scene, out):
    """A fresh interpreter, as the CLI is a fresh process: Mesa keeps compiled shaders within a
    process, so a second run in one process would draw its figures for less."""
    code = ("import grainreel, resource, sys; r = lambda: sum(resource.getrusage(resource.RUSAGE_SELF)[:2]); "
            "c = r(); grainreel.Simulation(grainreel.Scene.load(sys.argv[1]), output_dir=sys.argv[2], "
            "pictures=False).run(); print(r() - c)")
    began, cpu0 = time.perf_counter(), cpu(resource.RUSAGE_CHILDREN)
    inside = subprocess.run([sys.executable, "-c", code, str(scene), str(out)], check=True, capture_output=True, text=True)
    RUN_ONLY.append(float(inside.stdout))
    return cpu(resource.RUSAGE_CHILDREN) - cpu0, time.perf_counter() - began


RUN_ONLY = []  # CPU seconds of Scene.load + Simulation.run inside each Python process


def startup(command):
    """CPU seconds of a process that starts and does next to nothing (median of 5)."""
    values = []
    for _ in range(5):
        c = cpu(resource.RUSAGE_CHILDREN)
        subprocess.run(command, check=True, capture_output=True)
        values.append(cpu(resource.RUSAGE_CHILDREN) - c)
    return statistics.median(values)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--binary", default=str(ROOT / "build" / "bin" / "grainreel"))
    parser.add_argument("--no-trajectories", action="store_true", help="CLI and Python only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        folder = pathlib.Path(folder)
        scenes = {"cli": SCENE}
        for fmt in () if args.no_trajectories else ("extxyz", "gsd", "vtp"):
            path = folder / f"{fmt}.toml"
            path.write_text(SCENE.read_text() + f'\n[[trajectory]]\nname = "t"\nformat = "{fmt}"\ninterval = 1e-3\n')
            scenes[f"cli + {fmt} every 1 ms"] = path
        times = {name: [] for name in [*scenes, "python"]}
        for k in range(args.repeats):
            for name, scene in scenes.items():
                times[name].append(cli(args.binary, scene, folder / f"out{k}-{name[-12:].replace(' ', '_')}"))
            times["python"].append(python(SCENE, folder / f"out{k}-python"))
        base = statistics.median(c for c, _ in times["cli"])
        print(f"{'case':28} {'CPU s':>7} {'ratio':>7} {'wall s':>7}   (CPU min-max, {args.repeats} runs)")
        for name, values in times.items():
            c = [v[0] for v in values]
            m = statistics.median(c)
            w = statistics.median(v[1] for v in values)
            print(f"{name:28} {m:7.3f} {m / base:7.3f} {w:7.3f}   ({min(c):.3f}-{max(c):.3f})")
        cli_start = startup([args.binary, "check", str(SCENE), "--quiet"])
        python_start = startup([sys.executable, "-c", "import grainreel"])
        run = statistics.median(RUN_ONLY)
        print(f"start-up: grainreel check {cli_start:.3f} s, python -c 'import grainreel' {python_start:.3f} s")
        print(f"the run alone: CLI - its start-up {base - cli_start:.3f} s, Python's load + run {run:.3f} s, "
              f"ratio {run / (base - cli_start):.3f}")


if __name__ == "__main__":
    main()
