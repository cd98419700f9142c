"""Trajectories read back by the readers users open them with, field by field against the state
dumps of the same run: ASE (extxyz), the gsd package (GSD, HOOMD schema), VTK's XML reader (.vtp)."""
import os
import signal
import subprocess
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import SMALL_SCENE, SOURCE_DIR, binary, dumps, run_scene

TRAJECTORIES = """
[[trajectory]]
name = "traj_x"
format = "extxyz"
interval = 2e-3
fields = ["position", "velocity", "omega", "diameter", "id", "collisions"]

[[trajectory]]
name = "traj_g"
format = "gsd"
interval = 2e-3
fields = ["velocity", "omega", "diameter", "id", "collisions"]

[[trajectory]]
name = "traj_v"
format = "vtp"
interval = 2e-3
fields = ["collisions", "velocity", "omega", "diameter", "id"]

[[trajectory]]
name = "chosen"
format = "extxyz"
times = [0.004, 0.01]
fields = ["omega"]
particles = [7, 3, 120]
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = run_scene(tmp_path_factory.mktemp("readers"), SMALL_SCENE + TRAJECTORIES)
    return out, dumps(out)


def check_frame(t, dumped, position, velocity, omega, diameter, ids, exact=True):
    """One frame's columns against the dump at t: x-z plane as 3D with y = 0."""
    cast = (lambda a: a) if exact else (lambda a: a.astype(np.float32))
    assert np.array_equal(ids, dumped["id"].astype(int)), t
    assert np.array_equal(position[:, 0], cast(dumped["x"])), t
    assert np.all(position[:, 1] == 0), t
    assert np.array_equal(position[:, 2], cast(dumped["z"])), t
    assert np.array_equal(velocity[:, 0], cast(dumped["vx"])), t
    assert np.all(velocity[:, 1] == 0), t
    assert np.array_equal(velocity[:, 2], cast(dumped["vz"])), t
    assert np.array_equal(omega, dumped["omega"]), t
    assert np.array_equal(diameter, cast(dumped["d"])), t


def test_ase_reads_the_extxyz_frames_equal_to_the_dumps(run):
    import ase.io

    out, dumped = run
    frames = ase.io.read(out / "traj_x.extxyz", index=":", format="extxyz")
    assert [a.info["Time"] for a in frames] == sorted(dumped)
    for atoms in frames:
        t = atoms.info["Time"]
        check_frame(t, dumped[t], atoms.get_positions(), atoms.arrays["velo"], atoms.arrays["omega"],
                    atoms.arrays["diameter"], atoms.arrays["id"])
        assert np.allclose(np.diag(atoms.cell), [12.2e-3, 1e-3, atoms.cell[2, 2]])
        assert atoms.arrays["collisions"].min() >= 0


def test_gsd_package_reads_the_gsd_frames_equal_to_the_dumps(run):
    import gsd.hoomd

    out, dumped = run
    with gsd.hoomd.open(str(out / "traj_g.gsd"), "rb") as traj:
        assert len(traj) == len(dumped)
        for k, frame in enumerate(traj):
            t = float(frame.log["time"][0])
            assert t == sorted(dumped)[k]
            assert frame.configuration.step == k
            assert frame.particles.N == 120
            check_frame(t, dumped[t], frame.particles.position, frame.particles.velocity,
                        frame.log["particles/omega"], frame.particles.diameter, frame.log["particles/id"],
                        exact=False)


def test_vtk_reads_the_vtp_frames_listed_in_the_pvd_equal_to_the_dumps(run):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    out, dumped = run
    datasets = ET.parse(out / "traj_v.pvd").getroot().findall("./Collection/DataSet")
    assert [float(d.get("timestep")) for d in datasets] == sorted(dumped)
    for d in datasets:
        reader = vtkXMLPolyDataReader()
        reader.SetFileName(str(out / d.get("file")))
        reader.Update()
        poly = reader.GetOutput()
        assert poly.GetNumberOfPoints() == 120 and poly.GetNumberOfVerts() == 120
        point = lambda name: vtk_to_numpy(poly.GetPointData().GetArray(name))
        t = float(d.get("timestep"))
        check_frame(t, dumped[t], vtk_to_numpy(poly.GetPoints().GetData()), point("velocity"), point("omega"),
                    point("diameter"), point("id"))


def test_the_three_formats_carry_the_same_collision_counts(run):
    import ase.io
    import gsd.hoomd
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    out, _ = run
    xyz = [a.arrays["collisions"] for a in ase.io.read(out / "traj_x.extxyz", index=":", format="extxyz")]
    with gsd.hoomd.open(str(out / "traj_g.gsd"), "rb") as traj:
        hoomd = [f.log["particles/collisions"] for f in traj]
    vtp = []
    for k in range(len(xyz)):
        reader = vtkXMLPolyDataReader()
        reader.SetFileName(str(out / f"traj_v_{k:06d}.vtp"))
        reader.Update()
        vtp.append(vtk_to_numpy(reader.GetOutput().GetPointData().GetArray("collisions")))
    for a, b, c in zip(xyz, hoomd, vtp):
        assert np.array_equal(a, b) and np.array_equal(a, c)
    assert xyz[0].sum() == 0  # t = 0: no collision yet after the bottom went
    assert sum(int(a.sum()) for a in xyz[1:]) > 0  # a falling pile collides


def test_chosen_particles_at_listed_times(run):
    import ase.io

    out, dumped = run
    frames = ase.io.read(out / "chosen.extxyz", index=":", format="extxyz")
    assert [a.info["Time"] for a in frames] == [0.004, 0.01]
    for atoms in frames:
        t = atoms.info["Time"]
        assert np.array_equal(atoms.get_positions()[:, 0], dumped[t]["x"][[2, 6, 119]])
        assert np.array_equal(atoms.arrays["omega"], dumped[t]["omega"][[2, 6, 119]])
        assert "velo" not in atoms.arrays


def test_a_trajectory_that_cannot_be_put_in_place_fails_before_the_run(tmp_path):
    out = tmp_path / "out"
    (out / "traj_g.gsd").mkdir(parents=True)
    scene = tmp_path / "scene.toml"
    scene.write_text(SMALL_SCENE + TRAJECTORIES)
    result = subprocess.run([binary(), "run", str(scene), "-o", str(out), "--quiet"], capture_output=True, text=True)
    assert result.returncode == 1
    assert "traj_g.gsd: trajectory[traj_g] cannot be written" in result.stderr
    assert not (out / "summary.json").exists()


def test_a_resumed_run_writes_the_trajectories_of_an_uninterrupted_one(tmp_path):
    scene = str(SOURCE_DIR / "examples" / "paper" / "fig1b.toml")
    extra = TRAJECTORIES.replace("2e-3", "1e-3").replace('times = [0.004, 0.01]', 'times = [0.004, 0.02]')
    (tmp_path / "traj.toml").write_text(open(scene).read() + extra)
    common = ["--no-movies", "--quiet", "--set", "run.duration=0.03", "--set", "run.checkpoint_interval=0.004"]
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    subprocess.run([binary(), "run", str(tmp_path / "traj.toml"), "-o", str(whole), *common], check=True)
    child = subprocess.Popen([binary(), "run", str(tmp_path / "traj.toml"), "-o", str(parts), *common])
    while not (parts / "checkpoint-000002.ckpt").exists() and child.poll() is None:
        time.sleep(0.005)
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert child.returncode == -signal.SIGKILL, "the run ended before it could be killed"
    subprocess.run([binary(), "run", str(tmp_path / "traj.toml"), "-o", str(parts), "--resume", *common], check=True)
    names = ["traj_x.extxyz", "traj_g.gsd", "traj_v.pvd", "chosen.extxyz"] + [f"traj_v_{k:06d}.vtp" for k in range(31)]
    for name in names:
        assert (parts / name).read_bytes() == (whole / name).read_bytes(), name


def test_trajectories_change_nothing_else(run, tmp_path):
    out, _ = run
    plain = run_scene(tmp_path, SMALL_SCENE)
    for name in ["timeseries.csv", "state_t0.01.csv", "strip.png"]:
        assert (plain / name).read_bytes() == (out / name).read_bytes(), name
