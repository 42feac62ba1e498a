"""`grainscope export --vtk / --lammps-dump / --lammps-data` read back by the real readers:
VTK's XML reader (Debian python3-vtk9) and LAMMPS itself (Debian lammps, `lmp`)."""
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

import grainscope
from conftest import run_gs, SOURCE

import vtk  # noqa: E402 (Debian python3-vtk9)
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402


def read_vtp(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    assert r.GetErrorCode() == 0, path
    return r.GetOutput()


def test_vtk_files_hold_the_snapshots(tiny_run, tmp_path):
    out = tmp_path / "vtk"
    run_gs("export", tiny_run, "--vtk", str(out), "--every", "3", "--quiet")
    run = grainscope.open(tiny_run)
    infos = run.snapshots[::3]
    pvd = ET.parse(out / "run.pvd").getroot()
    sets = pvd.find("Collection").findall("DataSet")
    assert len(sets) == 3 * len(infos)
    assert [float(d.get("timestep")) for d in sets[::3]] == [i.t for i in infos]
    density = run.scene["packing"]["density"]
    for info in (infos[0], infos[len(infos) // 2], infos[-1]):
        snap = run.snapshot(step=info.step)
        n, m = len(snap.r), len(snap.contacts["fn"])
        disks = read_vtp(out / f"disks_{info.name}.vtp")
        assert disks.GetNumberOfPoints() == n and disks.GetNumberOfVerts() == n
        pd = disks.GetPointData()
        names = {pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())}
        assert names == {"radius", "velocity", "omega", "theta", "kinetic_energy", "nonaffine_displacement",
                         "coordination", "id"}
        assert np.array_equal(vtk_to_numpy(disks.GetPoints().GetData())[:, :2], snap.x)
        assert np.array_equal(vtk_to_numpy(pd.GetArray("radius")), snap.r)
        assert np.array_equal(vtk_to_numpy(pd.GetArray("velocity"))[:, :2], snap.v)
        assert np.array_equal(vtk_to_numpy(pd.GetArray("omega")), snap.omega)
        assert np.allclose(vtk_to_numpy(pd.GetArray("kinetic_energy")), snap.kinetic_energy(density), rtol=1e-14, atol=0)
        coordination = np.bincount(snap.contacts["ij"].ravel(), minlength=n)
        assert np.array_equal(vtk_to_numpy(pd.GetArray("coordination")), coordination)
        net = read_vtp(out / f"contacts_{info.name}.vtp")
        assert net.GetNumberOfLines() == m
        cd = net.GetCellData()
        assert np.array_equal(vtk_to_numpy(cd.GetArray("fn")), snap.contacts["fn"])
        assert np.array_equal(vtk_to_numpy(cd.GetArray("ft")), snap.contacts["ft"])
        assert np.array_equal(vtk_to_numpy(cd.GetArray("status")), snap.contacts["status"])
        lines = vtk_to_numpy(net.GetLines().GetConnectivityArray()).reshape(-1, 2)
        assert np.array_equal(lines, snap.contacts["ij"])
        branch = snap.x[snap.contacts["ij"][:, 1]] - snap.x[snap.contacts["ij"][:, 0]]
        assert np.array_equal(vtk_to_numpy(cd.GetArray("branch"))[:, :2], branch)
        walls = read_vtp(out / f"walls_{info.name}.vtp")
        corners = vtk_to_numpy(walls.GetPoints().GetData())
        assert corners[:, 0].min() == snap.walls[0] and corners[:, 0].max() == snap.walls[1]
        assert corners[:, 1].min() == snap.walls[2] and corners[:, 1].max() == snap.walls[3]


def test_export_bad_input_exits_2(tiny_run, tmp_path):
    r = run_gs("export", tiny_run, "--vtk", str(tmp_path / "v"), "--from", "1e9", check=False)
    assert r.returncode == 2 and "no snapshot in that range" in r.stderr
    r = run_gs("export", tiny_run, "--lammps-data", str(tmp_path / "d.lmp"), "--step", "7", check=False)
    assert r.returncode == 2 and "--step 7" in r.stderr and "no snapshot at that step" in r.stderr
    r = run_gs("export", tiny_run, "--lammps-data", "/nonexistent/dir/d.lmp", check=False)
    assert r.returncode == 2 and "/nonexistent/dir/d.lmp" in r.stderr
    r = run_gs("export", str(tmp_path / "missing.h5"), "--vtk", str(tmp_path / "v"), check=False)
    assert r.returncode == 2 and "missing.h5" in r.stderr
    r = run_gs("export", tiny_run, check=False)
    assert r.returncode == 2 and "nothing to write" in r.stderr


LMP = shutil.which("lmp")


def lammps(script: str, cwd) -> None:
    r = subprocess.run([LMP, "-log", "none", "-screen", "none"], input=script, text=True, cwd=cwd, capture_output=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_lammps_reads_the_data_file_and_it_comes_back(tiny_run, tmp_path):
    assert LMP, "LAMMPS (Debian: lammps) is needed"
    run = grainscope.open(tiny_run)
    info = run.snapshots[-1]
    snap = run.snapshot(step=info.step)
    run_gs("export", tiny_run, "--lammps-data", str(tmp_path / "packing.data"), "--step", str(info.step))
    lammps("dimension 2\nboundary f f p\natom_style sphere\nread_data packing.data\nwrite_data back.data\n", tmp_path)
    text = (tmp_path / "back.data").read_text()
    assert f"{len(snap.r)} atoms" in text
    bounds = {line.split()[2]: (float(line.split()[0]), float(line.split()[1]))
              for line in text.splitlines() if line.endswith(("xlo xhi", "ylo yhi"))}
    assert bounds["xlo"] == (snap.walls[0], snap.walls[1]) and bounds["ylo"] == (snap.walls[2], snap.walls[3])
    atoms = np.loadtxt([l for l in text.split("Atoms")[1].split("Velocities")[0].splitlines()[2:] if l.strip()])
    atoms = atoms[np.argsort(atoms[:, 0])]
    assert np.array_equal(atoms[:, 0].astype(int), np.arange(1, len(snap.r) + 1))
    assert np.allclose(atoms[:, 2], 2 * snap.r, rtol=1e-15, atol=0)
    assert np.allclose(atoms[:, 4:6], snap.x, rtol=1e-15, atol=0)
    density = run.scene["packing"]["density"]
    mass = atoms[:, 3] * 4.0 / 3.0 * np.pi * (atoms[:, 2] / 2) ** 3
    assert np.allclose(mass, density * np.pi * snap.r**2, rtol=1e-12, atol=0)
    # LAMMPS's own file imported by grainscope again (a periodic scene's packing, one step run):
    # the same disks in the same order, the same 2D density, the walls' box.
    again = tmp_path / "again.h5"
    run_gs("run", os.path.join(SOURCE, "scenes", "lammps_compression.toml"), "--set",
           f"packing.file={tmp_path / 'back.data'}", "--set", "run.steps=1", "-o", str(again), "--force", "--quiet")
    with grainscope.open(str(again)) as back:
        packing = back.scene["packing"]
        assert packing["n"] == len(snap.r)
        assert packing["density"] == pytest.approx(density, rel=1e-12)
        assert packing["lx"] == pytest.approx(snap.walls[1] - snap.walls[0], rel=1e-15)
        assert packing["ly"] == pytest.approx(snap.walls[3] - snap.walls[2], rel=1e-15)
        one = back.snapshot(step=1)
        dt = back.attrs["dt"]
    assert np.array_equal(one.r, snap.r)
    # One step from the same positions (with the velocities the data file carried).
    moved = np.abs(one.x - snap.x).max()
    assert moved <= 2 * np.abs(snap.v).max() * dt + 1e-9, moved
    # That periodic run exported: the branch vectors are the nearest images (no contact longer
    # than its two radii), the walls file is the periodic box.
    out = tmp_path / "periodic"
    run_gs("export", str(again), "--vtk", str(out), "--quiet")
    net = read_vtp(out / "contacts_0000000001.vtp")
    branch = vtk_to_numpy(net.GetCellData().GetArray("branch"))[:, :2]
    ij = vtk_to_numpy(net.GetLines().GetConnectivityArray()).reshape(-1, 2)
    assert len(ij) == len(one.contacts["fn"]) > 0
    assert (np.linalg.norm(branch, axis=1) <= one.r[ij[:, 0]] + one.r[ij[:, 1]]).all()
    across = np.linalg.norm(one.x[ij[:, 1]] - one.x[ij[:, 0]], axis=1) > 0.5 * one.box[2]
    assert across.any(), "some contacts cross the periodic edge"
    corners = vtk_to_numpy(read_vtp(out / "walls_0000000001.vtp").GetPoints().GetData())
    assert corners[:, 0].min() == one.box[0] and corners[:, 0].max() == one.box[0] + one.box[2]


def test_lammps_reads_the_dump(tiny_run, tmp_path):
    assert LMP, "LAMMPS (Debian: lammps) is needed"
    run = grainscope.open(tiny_run)
    infos = run.snapshots[-4:]
    run_gs("export", tiny_run, "--lammps-dump", str(tmp_path / "run.dump"), "--from", str(infos[0].t), "--quiet")
    run_gs("export", tiny_run, "--lammps-data", str(tmp_path / "packing.data"), "--step", str(infos[0].step))
    frames = (tmp_path / "run.dump").read_text().count("ITEM: TIMESTEP")
    assert frames == len(infos)
    target = infos[2]
    lammps("dimension 2\nboundary f f p\natom_style sphere\nread_data packing.data\n"
           f"read_dump run.dump {target.step} x y vx vy box yes\n"
           "write_dump all custom out.dump id x y vx vy modify format float %.17g sort id\n", tmp_path)
    rows = np.loadtxt(tmp_path / "out.dump", skiprows=9)
    snap = run.snapshot(step=target.step)
    assert np.array_equal(rows[:, 0].astype(int), np.arange(1, len(snap.r) + 1))
    assert np.allclose(rows[:, 1:3], snap.x, rtol=1e-15, atol=0)
    assert np.allclose(rows[:, 3:5], snap.v, rtol=1e-15, atol=0)
    bonds = (tmp_path / "run.dump.contacts").read_text()
    assert bonds.count("ITEM: ENTRIES index batom1 batom2 fn ft status") == len(infos)
