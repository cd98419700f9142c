"""grainreel from Python: scenes, runs, their state as numpy arrays and their outputs.

A thin layer over the grainreel command's own code (the C++ extension _grainreel): a Simulation
runs a scene exactly as `grainreel run` does and writes the same outputs into its output folder;
Python gets control back between events (run_until), reads the state there, and Ctrl-C stops the
run at its current event with KeyboardInterrupt, the state intact (run_until again goes on).

State arrays are copies taken at the call (positions and velocities N x 2 in the x-z plane,
omega, diameters, masses and ids of length N, row k being the paper's particle k + 1).
"""
import csv as _csv
import json as _json
import os as _os
import pathlib as _pathlib
import re as _re
import subprocess as _subprocess
import tempfile as _tempfile

import numpy as _np

from . import _grainreel

__all__ = ["Scene", "Simulation", "SceneError", "sweep", "tradeoff"]

_PROBLEM = _re.compile(r"^(?P<file>.*?):(?P<line>\d+): (?P<key>[^:]+): (?P<message>.*)$")


class SceneError(ValueError):
    """A scene's problems, all of them, as `grainreel check` prints them. `problems` lists each as
    a dict with file, line (int, or None), key and message; str() is the CLI's text."""

    def __init__(self, lines):
        super().__init__("\n".join(lines))
        self.problems = []
        for text in lines:
            m = _PROBLEM.match(text)
            if m:
                self.problems.append({"file": m["file"], "line": int(m["line"]), "key": m["key"],
                                      "message": m["message"], "text": text})
            else:
                self.problems.append({"file": None, "line": None, "key": None, "message": text, "text": text})


def _toml_value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return _json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as a TOML value")


def _overrides(overrides):
    return [f"{k}={_toml_value(v)}" for k, v in (overrides or {}).items()]


def _translate(call, *args):
    try:
        return call(*args)
    except _grainreel.SceneError as e:
        raise SceneError(list(e.problem_lines)) from None


class Scene:
    """A parsed, validated scene (docs/scene.md). Bad keys or values raise SceneError."""

    def __init__(self, core):
        self._core = core

    @classmethod
    def load(cls, path, overrides=None):
        """The scene file at path, with overrides {key.path: value} as `--set` gives them."""
        return cls(_translate(_grainreel.Scene.load, str(path), _overrides(overrides)))

    @classmethod
    def from_toml(cls, text, source="<text>.toml", overrides=None):
        """A scene from TOML text; source names it in messages and resolves relative paths."""
        return cls(_translate(_grainreel.Scene.from_toml, text, str(source), _overrides(overrides)))

    def check(self):
        """What `grainreel check` checks beyond the file: the start file and every particle."""
        _translate(self._core.check)

    @property
    def name(self):
        return self._core.name

    @property
    def duration(self):
        return self._core.duration

    @property
    def warnings(self):
        return list(self._core.warnings)

    def resolved_toml(self):
        return self._core.resolved_toml()


class Simulation:
    """One run of a scene into output_dir (default out/<scene name>, as the CLI's). With
    pictures=False the movies and snapshot strips are left out, as `grainreel run --no-movies`."""

    def __init__(self, scene, output_dir=None, pictures=True, collision_window=None):
        """collision_window (s): count each particle's collisions over that window from t = 0, for
        collisions() and render(colour="collisions"); None: nothing is counted (no cost)."""
        self._core = _grainreel.Simulation(scene._core, "" if output_dir is None else str(output_dir), pictures,
                                           0.0 if collision_window is None else float(collision_window))

    def relax(self):
        """The preparation: lattice, velocities, relaxation; the state at t = 0 then."""
        self.run_until(0.0)

    def run_until(self, t):
        """Runs to time t (s). Past the scene's run.duration: to the end, as run()."""
        _translate(self._core.run_until, float(t))

    def run(self):
        """Runs to the end and writes every output as `grainreel run` does."""
        _translate(self._core.run_until, float("inf"))
        return self.summary()

    @property
    def time(self):
        return self._core.time

    @property
    def finished(self):
        return self._core.finished

    @property
    def duration(self):
        """run.duration of the scene (s)."""
        return self._core.duration

    @property
    def counts(self):
        """Events and collisions since t = 0 (before it: of the relaxation so far)."""
        return self._core.counts

    @property
    def output_dir(self):
        return _pathlib.Path(self._core.output_dir)

    def state(self):
        """Every per-particle array at time: {positions, velocities, omega, diameters, masses, ids}."""
        names = ("positions", "velocities", "omega", "diameters", "masses")
        return {**{name: self._core.column(name) for name in names}, "ids": self._core.ids()}

    @property
    def positions(self):
        """N x 2 (x, z) in m, a copy; row k is particle k + 1."""
        return self._core.column("positions")

    @property
    def velocities(self):
        """N x 2 (vx, vz) in m/s, a copy."""
        return self._core.column("velocities")

    @property
    def omega(self):
        """Angular velocities in rad/s (counter-clockwise positive), a copy."""
        return self._core.column("omega")

    @property
    def diameters(self):
        return self._core.column("diameters")

    @property
    def ids(self):
        """The paper's particle numbers, 1 to N."""
        return self._core.ids()

    def collisions(self):
        """Collisions per particle (with particles and walls) in the last collision_window, a copy."""
        return self._core.collisions()

    def render(self, colour="collisions", width=360, height=1080, max_collisions=10.0, backend="auto"):
        """The state as a movie frame of the scene's kind (README, "Pictures"): H x W x 4 uint8 RGBA.
        colour: "collisions" (needs collision_window), "spin", "speed", "omega" or "plain"."""
        return self._core.render(colour, int(width), int(height), float(max_collisions), backend)

    def _repr_png_(self):
        """A notebook's picture of the current state (collisions when counted, else speed)."""
        try:
            pixels = self.render("collisions", 240, 720)
        except RuntimeError:
            pixels = self.render("speed", 240, 720)
        with _tempfile.TemporaryDirectory() as folder:
            path = _os.path.join(folder, "frame.png")
            _grainreel.write_png(pixels, path)
            with open(path, "rb") as f:
                return f.read()

    def summary(self):
        """summary.json of the finished run, as a dict."""
        return self._core.summary()

    def time_series(self):
        """timeseries.csv of the finished run as {column: numpy array}."""
        return _read_csv(self.output_dir / "timeseries.csv")

    def figures(self):
        """The paths of the figures the finished run wrote (each [[figure]]'s .png, .svg, .csv)."""
        outputs = self.summary()["outputs"]
        return [self.output_dir / name for name in outputs if name.endswith((".png", ".svg", ".csv"))
                and not name.startswith(("state_t", "timeseries"))]

    def figure_data(self, name):
        """A figure's plotted numbers (NAME.csv) as {column: numpy array}."""
        return _read_csv(self.output_dir / f"{name}.csv")


def _read_csv(path):
    with open(path, newline="") as f:
        rows = list(_csv.reader(f))
    header, body = rows[0], rows[1:]
    columns = {}
    for i, name in enumerate(header):
        values = [r[i] if i < len(r) else "" for r in body]
        try:
            columns[name] = _np.array([float(v) if v != "" else _np.nan for v in values])
        except ValueError:
            columns[name] = _np.array(values)
    return columns


def _binary():
    """The grainreel command: $GRAINREEL_BINARY, this build's, or the installed one."""
    for path in (_os.environ.get("GRAINREEL_BINARY"), _grainreel.build_binary, _grainreel.installed_binary):
        if path and _os.access(path, _os.X_OK):
            return path
    raise RuntimeError("the grainreel command is not found: set GRAINREEL_BINARY")


def _cli(args):
    result = _subprocess.run([_binary(), *args], stderr=_subprocess.PIPE, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"grainreel {args[0]} exited {result.returncode}: {result.stderr.strip()}")


def _grid(values):
    return ",".join(_toml_value(v) for v in values)


def sweep(scene, grid, output_dir, seeds="1", zip=False, overrides=None, jobs=None, pictures="none"):
    """`grainreel sweep` (docs/sweep.md): the scene file over grid {key: [values]} and seeds, each
    run a process of its own; returns sweep.csv as {column: numpy array}. Running it again skips
    what is complete."""
    args = ["sweep", str(scene), "-o", str(output_dir), "--seeds", str(seeds), "--pictures", pictures, "--quiet"]
    for key, values in grid.items():
        args += ["--grid", f"{key}={_grid(values)}"]
    if zip:
        args.append("--zip")
    for item in _overrides(overrides):
        args += ["--set", item]
    if jobs:
        args += ["--jobs", str(jobs)]
    _cli(args)
    return _read_csv(_pathlib.Path(output_dir) / "sweep.csv")


def tradeoff(scene, vary, output_dir, seeds=(1, 2, 3), reference=0, overrides=None, jobs=None):
    """`grainreel tradeoff` (docs/tradeoffs.md): the scene at each setting of vary {key: [values]}
    (keys zipped) over seeds; returns tradeoff.csv as {column: numpy array}."""
    args = ["tradeoff", str(scene), "-o", str(output_dir), "--seeds", ",".join(str(s) for s in seeds),
            "--reference", str(reference)]
    for key, values in vary.items():
        args += ["--vary", f"{key}={_grid(values)}"]
    for item in _overrides(overrides):
        args += ["--set", item]
    if jobs:
        args += ["--jobs", str(jobs)]
    _cli(args)
    return _read_csv(_pathlib.Path(output_dir) / "tradeoff.csv")
