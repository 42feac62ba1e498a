"""The Python reader (python/grainscope) on a recorded biaxial_tiny, against `grainscope info
--json` and `grainscope export --csv`."""
import csv
import math
import os

import numpy as np
import pytest

import grainscope
from conftest import run_gs


def test_the_scene_and_the_root_as_info_says(tiny_run, tiny_info):
    with grainscope.open(tiny_run) as run:
        assert run.scene["scene"]["name"] == tiny_info["scene"]
        assert run.scene["packing"]["n"] == tiny_info["n"]
        assert run.attrs["last_stop"] == tiny_info["last_stop"]
        assert run.attrs["dt"] == tiny_info["dt"]


def test_the_series_equals_the_csv_export(tiny_run, tmp_path):
    run_gs("export", tiny_run, "--csv", str(tmp_path))
    with open(tmp_path / "series.csv") as f:
        rows = list(csv.DictReader(f))
    with grainscope.open(tiny_run) as run:
        s = run.series(dense=True)  # the CSV holds every row as the file does
        raw = {k: v for k, v in grainscope.Run(tiny_run)._f["series"].items()}
    assert len(rows) == len(s["t"])
    # The CSV keeps the file's row order; the reader sorts by t: compare as sets of (t, M_s).
    csv_pairs = sorted((float(r["t"]), float(r["sliding"])) for r in rows)
    got = sorted(zip(s["t"].tolist(), s["sliding"].tolist()))
    assert csv_pairs == got
    assert set(rows[0].keys()) == set(raw.keys())


def test_regular_rows_only_by_default(tiny_run, tiny_info):
    with grainscope.open(tiny_run) as run:
        regular = run.series()
        everything = run.series(dense=True)
    assert (regular["dense"] == 0).all()
    assert len(everything["t"]) == tiny_info["rows"]
    assert len(regular["t"]) < len(everything["t"])
    assert np.all(np.diff(regular["t"]) > 0)


def test_the_precursors_as_info_lists_them(tiny_run, tiny_info):
    with grainscope.open(tiny_run) as run:
        p = run.precursors()
    assert p is not None
    assert len(p["t_start"]) == len(tiny_info["precursors"])
    for k, e in enumerate(tiny_info["precursors"]):
        for key in ("t_start", "t_end", "sliding_min", "drop_fraction", "x_epicentre", "hot_share_rise"):
            want, got = e[key], float(p[key][k])
            assert (want is None and math.isnan(got)) or got == want, (k, key, got, want)


def test_a_pandas_frame_holds_the_same_columns(tiny_run):
    import pandas  # Debian python3-pandas (tools/install-deps)
    with grainscope.open(tiny_run) as run:
        d, f = run.series(), run.series(frame=True)
        p, q = run.precursors(frame=True), run.precursors()
    assert isinstance(f, pandas.DataFrame) and list(f.columns) == list(d.keys())
    assert np.array_equal(f["sliding"].to_numpy(), d["sliding"])
    assert len(p) == len(q["t_start"]) > 0 and np.array_equal(p["t_start"].to_numpy(), q["t_start"])


def test_a_snapshot_by_step_time_and_load(tiny_run):
    with grainscope.open(tiny_run) as run:
        infos = run.snapshots
        assert len(infos) > 2 and all(a.t <= b.t for a, b in zip(infos, infos[1:]))
        mid = infos[len(infos) // 2]
        by_step = run.snapshot(step=mid.step)
        by_time = run.snapshot(t=mid.t + 1e-12)
        f0 = run.scene["walls"]["f0"]
        by_load = run.snapshot(f_over_f0=mid.f_y / f0)
        n = run.scene["packing"]["n"]
    assert by_step.step == by_time.step == mid.step
    assert by_load.f_y == mid.f_y
    assert by_step.x.shape == (n, 2) and by_step.v.shape == (n, 2) and by_step.r.shape == (n,)
    c = by_step.contacts
    m = len(c["fn"])
    assert m > 0 and c["ij"].shape == (m, 2) and (c["ij"][:, 0] < c["ij"][:, 1]).all()
    assert set(np.unique(c["status"])) <= {0, 1}
    # A contact's disks overlap: |x_i - x_j| < r_i + r_j.
    i, j = c["ij"][:, 0], c["ij"][:, 1]
    assert (np.linalg.norm(by_step.x[i] - by_step.x[j], axis=1) < by_step.r[i] + by_step.r[j]).all()


def test_snapshots_are_stored_compressed_and_read_as_they_were(tiny_run, tiny_info):
    """h5py sees the filters (shuffle, deflate, the checksum) and undoes them itself; the reader
    gives the values info's raw size counts."""
    import h5py
    with grainscope.open(tiny_run) as run:
        count = len(run.snapshots)
        mid = run.snapshots[count // 2]
        s = run.snapshot(step=mid.step)
    with h5py.File(tiny_run, "r", locking=False) as f:
        x = f["snapshots"][mid.name]["x"]
        assert (x.compression, x.shuffle, x.fletcher32) == ("gzip", True, True)
        assert np.array_equal(x[()], s.x)
        assert x.id.get_storage_size() < x.nbytes
    sizes = tiny_info["sizes"]["snapshots"]
    assert sizes["count"] == count and sizes["raw_bytes"] > 1.25 * sizes["stored_bytes"]


def test_bad_input_says_what(tiny_run, tmp_path):
    with grainscope.open(tiny_run) as run:
        with pytest.raises(ValueError, match="exactly one"):
            run.snapshot()
        with pytest.raises(LookupError, match="no snapshot at step 7"):
            run.snapshot(step=7)
    other = tmp_path / "other.h5"
    import h5py
    with h5py.File(other, "w") as f:
        f["x"] = 1
    with pytest.raises(ValueError, match="not a grainscope run file"):
        grainscope.open(str(other))


def test_the_caught_states_of_an_event(tiny_run):
    with grainscope.open(tiny_run) as run:
        p = run.precursors()
        onset, peak = run.event_states(0)
        density = run.scene["packing"]["density"]
    assert onset is not None and peak is not None
    assert onset.t <= peak.t <= p["t_end"][0] + 0.01
    assert len(peak.contacts["fn"]) == 0  # states carry no contacts
    assert peak.kinetic_energy(density).sum() >= onset.kinetic_energy(density).sum()


def test_the_worked_example_runs(tiny_run, tmp_path):
    """docs/python.md's example, as written there, on the tiny run."""
    example = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "python_example.py")
    import runpy
    out = runpy.run_path(example, init_globals={"RUN": tiny_run, "OUT": str(tmp_path)}, run_name="__test__")
    assert out["first"]["t_start"] == pytest.approx(out["precursors"]["t_start"][0])
    assert os.path.getsize(tmp_path / "sliding_map.png") > 1000
    assert os.path.getsize(tmp_path / "ms_vs_load.png") > 1000
