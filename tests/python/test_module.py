"""The grainreel module: scenes and their errors, runs in steps, state arrays, Ctrl-C, and a run
equal to the CLI's to the bit."""
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import grainreel
from conftest import SMALL_SCENE, SOURCE_DIR, binary, dumps, read_dump, run_scene

PAPER = SOURCE_DIR / "examples" / "paper" / "fig1b.toml"


def test_bad_keys_raise_scene_error_with_every_problem_located():
    text = SMALL_SCENE.replace("seed = 3", "seed = 3\ncolour = 1").replace("row = 12", "row = 0")
    with pytest.raises(grainreel.SceneError) as error:
        grainreel.Scene.from_toml(text, "bad.toml")
    problems = error.value.problems
    assert {p["key"] for p in problems} >= {"colour", "lattice.row"}
    assert all(p["file"] == "bad.toml" and isinstance(p["line"], int) for p in problems)
    row = next(p for p in problems if p["key"] == "lattice.row")
    assert "allowed" in row["message"]


def test_overrides_are_checked_as_the_cli_checks_them(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL_SCENE)
    cli = subprocess.run([binary(), "check", str(scene), "--set", "material.particle.restitution=2"],
                         capture_output=True, text=True)
    with pytest.raises(grainreel.SceneError) as error:
        grainreel.Scene.load(scene, overrides={"material.particle.restitution": 2})
    assert [p["text"] for p in error.value.problems] == cli.stderr.splitlines()[:-1]
    assert grainreel.Scene.load(scene, overrides={"run.duration": 0.002}).duration == 0.002


def test_check_refuses_what_run_refuses(tmp_path):
    (tmp_path / "start.csv").write_text("x,z\n0.001,0.001\n0.0012,0.001\n")  # overlapping discs
    scene = grainreel.Scene.from_toml("version = 1\n[start]\nfile = \"start.csv\"\n", str(tmp_path / "s.toml"))
    with pytest.raises(Exception) as error:
        scene.check()
    assert "overlap" in str(error.value)


def test_runs_in_steps_with_arrays_in_paper_numbering(tmp_path):
    sim = grainreel.Simulation(grainreel.Scene.from_toml(SMALL_SCENE, str(tmp_path / "s.toml")),
                               output_dir=tmp_path / "out", pictures=False)
    sim.relax()
    assert sim.time == 0.0
    state = sim.state()
    assert state["positions"].shape == (120, 2) and state["omega"].shape == (120,)
    assert list(sim.ids[:3]) == [1, 2, 3]
    sim.run_until(0.004)
    assert sim.time == 0.004
    assert sim.counts["collisions"] > 0
    dumped = read_dump_at(tmp_path / "out", 0.004)
    # The arrays are the state of the dump of that time, to the bit.
    assert np.array_equal(sim.positions[:, 0], dumped["x"]) and np.array_equal(sim.omega, dumped["omega"])
    copy = sim.positions
    copy[:] = 0  # a copy: the run does not see it
    sim.run()
    assert sim.finished and sim.time == 0.01
    assert sim.summary()["status"] == "completed"
    assert np.array_equal(sim.velocities[:, 1], read_dump_at(tmp_path / "out", 0.01)["vz"])
    series = sim.time_series()
    assert len(series["t"]) == 11 and series["t"][-1] == 0.01


def read_dump_at(out, t):
    return dumps(out)[t]


def test_the_python_run_of_fig1b_equals_the_cli_run_to_the_bit(tmp_path):
    sets = {"run.duration": 0.01, "run.dump_times": [0.0, 0.005, 0.01]}
    cli = tmp_path / "cli"
    args = [binary(), "run", str(PAPER), "-o", str(cli), "--no-movies", "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    subprocess.run(args, check=True)
    sim = grainreel.Simulation(grainreel.Scene.load(PAPER, overrides=sets), output_dir=tmp_path / "py", pictures=False)
    for t in (0.0, 0.0031, 0.007):  # pauses are runUntil boundaries: they change nothing
        sim.run_until(t)
    sim.run()
    names = ["timeseries.csv", "state_t0.csv", "state_t0.005.csv", "state_t0.01.csv", "fig2b.csv"]
    for name in names:
        assert (tmp_path / "py" / name).read_bytes() == (cli / name).read_bytes(), name
    assert any(p.name == "fig2b.png" for p in sim.figures())


def test_ctrl_c_raises_keyboard_interrupt_and_the_run_goes_on_unchanged(tmp_path):
    sim = grainreel.Simulation(grainreel.Scene.load(PAPER), output_dir=tmp_path / "py", pictures=False)
    sim.relax()
    timer = threading.Timer(0.2, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run_until(sim.duration)
    timer.join()
    stopped = sim.time
    assert 0.0 < stopped < sim.duration, "the run ended before the signal"
    assert np.all(np.isfinite(sim.positions)) and sim.counts["collisions"] > 0
    sim.run()
    cli = tmp_path / "cli"
    subprocess.run([binary(), "run", str(PAPER), "-o", str(cli), "--no-movies", "--quiet"], check=True)
    for name in ["timeseries.csv", "fig2b.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (cli / name).read_bytes(), name


@pytest.mark.parametrize("script", ["fig2b_curve.py", "small_sweep.py"])
def test_the_examples_run(tmp_path, script):
    env = dict(os.environ)
    result = subprocess.run([sys.executable, str(SOURCE_DIR / "examples" / "python" / script), "0.005", str(tmp_path)],
                            capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    assert any(tmp_path.glob("*.png"))


def test_render_gives_rgba_rows_and_a_notebook_picture(tmp_path):
    scene = grainreel.Scene.from_toml(SMALL_SCENE, str(tmp_path / "s.toml"))
    sim = grainreel.Simulation(scene, output_dir=tmp_path / "out", pictures=False, collision_window=1e-3)
    sim.run_until(0.005)
    counts = sim.collisions()
    assert counts.shape == (120,) and counts.sum() > 0
    image = sim.render("collisions", width=64, height=128)
    assert image.shape == (128, 64, 4) and image.dtype == np.uint8
    assert len(np.unique(image[..., 0])) > 2  # discs, background and greys between
    assert sim._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError):
        sim.render("dv", 64, 128)
    plain = grainreel.Simulation(scene, output_dir=tmp_path / "plain", pictures=False)
    plain.relax()
    with pytest.raises(RuntimeError, match="collision_window"):
        plain.render("collisions", 64, 128)
    assert plain.render("speed", 64, 128).shape == (128, 64, 4)


def test_sweep_returns_the_gathered_table_as_columns(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL_SCENE)
    table = grainreel.sweep(scene, {"material.particle.restitution": [0.5, 0.9]}, tmp_path / "sweep",
                            overrides={"run.duration": 0.004}, jobs=2)
    assert len(table["collisions"]) == 2
    assert table["collisions"][0] != table["collisions"][1]


def test_tradeoff_returns_the_table_of_its_settings(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL_SCENE.replace("dump_interval = 2e-3\n", "") +
                     '[[figure]]\nname = "k"\nkind = "profile"\ntimes = [0.004]\n')
    table = grainreel.tradeoff(scene, {"material.particle.restitution": [0.9, 0.8]}, tmp_path / "tradeoff",
                               seeds=(1, 2), overrides={"run.duration": 0.004}, jobs=2)
    assert len(table["collisions"]) == 2 and "err_k" in table
    assert (tmp_path / "tradeoff" / "pareto.png").exists()


def test_a_simulation_dropped_mid_run_stops_as_ctrl_c_stops_the_cli_and_resumes(tmp_path):
    import gc

    scene_file = tmp_path / "s.toml"
    scene_file.write_text(SMALL_SCENE)
    sim = grainreel.Simulation(grainreel.Scene.load(scene_file), output_dir=tmp_path / "py")
    sim.run_until(0.004)
    del sim
    gc.collect()
    import json

    summary = json.loads((tmp_path / "py" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["sim_time"] == 0.004
    subprocess.run([binary(), "run", str(scene_file), "-o", str(tmp_path / "py"), "--resume", "--quiet"], check=True)
    whole = run_scene(tmp_path, SMALL_SCENE)
    for name in ["timeseries.csv", "state_t0.01.csv", "strip.png"]:
        assert (tmp_path / "py" / name).read_bytes() == (whole / name).read_bytes(), name
