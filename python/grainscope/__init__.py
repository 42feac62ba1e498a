"""Read grainscope run files (HDF5) from Python: h5py and numpy only (pandas when present).

    import grainscope
    run = grainscope.open("runs/biaxial_small.h5")
    s = run.series()                      # dict: column -> numpy array (regular rows)
    first = run.precursors()["t_start"][0]
    snap = run.snapshot(t=first)          # the snapshot nearest that time, with its contacts

The layout is docs/run-file.md; this module reads it and names nothing else. Units are the
paper's: density = length = pressure = 1, time = L sqrt(rho/p); forces per unit length
(2D). Disk arrays are in disk-id order (row k is disk k in every snapshot); x and v are N x 2.
"""

from __future__ import annotations

import dataclasses
import tomllib
from typing import Any

import h5py
import numpy as np

__all__ = ["open", "Run", "Snapshot", "SnapshotInfo"]


@dataclasses.dataclass(frozen=True)
class SnapshotInfo:
    """One group of /snapshots: its name, step, time, applied forces and flags."""

    name: str
    step: int
    t: float
    f_x: float
    f_y: float
    phase: int
    dense: bool  # kept by the precursor trigger
    stop: bool   # written by a segment's stop


@dataclasses.dataclass
class Snapshot:
    """A snapshot's data. Disks in id order; contacts one row per touching pair (i < j)."""

    step: int
    t: float
    f_x: float
    f_y: float
    phase: int
    x: np.ndarray       # N x 2, centres
    v: np.ndarray       # N x 2, velocities
    theta: np.ndarray   # N, orientations
    omega: np.ndarray   # N, angular velocities
    r: np.ndarray       # N, radii
    walls: np.ndarray   # x_left, x_right, y_bottom, y_top
    contacts: dict[str, np.ndarray]  # ij (M x 2), status (0 C, 1 S), fn, ft, point (M x 2), normal (M x 2)
    box: np.ndarray | None = None    # periodic scenes: x_lo, y_lo, lx, ly

    def kinetic_energy(self, density: float = 1.0) -> np.ndarray:
        """Each disk's kinetic energy, translation and rotation (m = density pi r^2, I = m r^2 / 2)."""
        m = density * np.pi * self.r**2
        return 0.5 * m * (self.v**2).sum(axis=1) + 0.25 * m * self.r**2 * self.omega**2

    def sliding(self) -> np.ndarray:
        """The sliding contacts (status S): a boolean mask over the contacts."""
        return self.contacts["status"] == 1


def _snapshot(group: h5py.Group) -> Snapshot:
    def arr(name: str, cols: int = 0) -> np.ndarray:
        a = group[name][()] if name in group else np.zeros((0,))
        return a.reshape(-1, cols) if cols else a.reshape(-1)

    a = group.attrs
    contacts = {
        "ij": arr("contact_ij", 2).astype(np.int64),
        "status": arr("contact_status").astype(np.int64),
        "fn": arr("contact_fn"),
        "ft": arr("contact_ft"),
        "point": arr("contact_point", 2),
        "normal": arr("contact_normal", 2),
    }
    return Snapshot(
        step=int(a["step"]), t=float(a["t"]), f_x=float(a["f_x"]), f_y=float(a["f_y"]), phase=int(a["phase"]),
        x=arr("x", 2), v=arr("v", 2), theta=arr("theta"), omega=arr("omega"), r=arr("r"), walls=arr("walls"),
        contacts=contacts, box=arr("box") if "box" in group else None)


def _table(group: h5py.Group) -> dict[str, np.ndarray]:
    return {name: group[name][()] for name in group if isinstance(group[name], h5py.Dataset)}


def _frame(table: dict[str, np.ndarray]):
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError("frame=True needs pandas (Debian: python3-pandas); without it the table is a dict") from e
    return pandas.DataFrame(table)


class Run:
    """An open run file. Use as a context manager, or call close()."""

    def __init__(self, path: str):
        self.path = str(path)
        self._f = h5py.File(self.path, "r")
        if "series" not in self._f or "scene" not in self._f:
            self._f.close()
            raise ValueError(f"{self.path}: not a grainscope run file (no /series or /scene)")
        self._infos: list[SnapshotInfo] | None = None

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> "Run":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ---- the file -----------------------------------------------------------------------
    @property
    def attrs(self) -> dict[str, Any]:
        """The root attributes (version, commit, wall_seconds, steps_run, last_stop, dt, ...)."""
        return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in self._f.attrs.items()}

    @property
    def scene_text(self) -> str:
        s = self._f["scene"][()]
        return s.decode() if isinstance(s, bytes) else str(s)

    @property
    def scene(self) -> dict[str, Any]:
        """The resolved scene (/scene, TOML) as a dict: run["packing"]["n"] and so on."""
        return tomllib.loads(self.scene_text)

    # ---- /series ------------------------------------------------------------------------
    def series(self, dense: bool = False, frame: bool = False):
        """The time series: a dict column -> array in time order (a pandas DataFrame with
        frame=True). Regular rows only unless dense=True (then the trigger's dense rows too,
        marked by the column 'dense')."""
        t = _table(self._f["series"])
        if not dense and "dense" in t:
            keep = t["dense"] == 0
            t = {k: v[keep] for k, v in t.items()}
        order = np.argsort(t["t"], kind="stable")
        t = {k: v[order] for k, v in t.items()}
        return _frame(t) if frame else t

    # ---- /events ------------------------------------------------------------------------
    @property
    def events(self) -> dict[str, dict[str, Any]]:
        """The events that happened, as their attributes: failure, loading_start, ... (the
        tables precursors and cells are read by precursors() and cells())."""
        out = {}
        for name, g in self._f.get("events", {}).items():
            if name in ("precursors", "cells"):
                continue
            out[name] = dict(g.attrs)
        return out

    def precursors(self, frame: bool = False):
        """/events/precursors, one row per event (the detector's and the catalogue's columns);
        None when the run has no table."""
        g = self._f.get("events/precursors")
        if g is None:
            return None
        t = _table(g)
        return _frame(t) if frame else t

    def cells(self, frame: bool = False):
        """/events/cells: M_s averaged over the averaged rule's cells; None when absent."""
        g = self._f.get("events/cells")
        if g is None:
            return None
        t = _table(g)
        return _frame(t) if frame else t

    # ---- /snapshots ---------------------------------------------------------------------
    @property
    def snapshots(self) -> list[SnapshotInfo]:
        """Every snapshot, in time order."""
        if self._infos is None:
            infos = []
            for name, g in self._f.get("snapshots", {}).items():
                a = g.attrs
                infos.append(SnapshotInfo(name=name, step=int(a["step"]), t=float(a["t"]), f_x=float(a["f_x"]),
                                          f_y=float(a["f_y"]), phase=int(a["phase"]), dense=bool(a.get("dense", 0)),
                                          stop=bool(a.get("stop", 0))))
            self._infos = sorted(infos, key=lambda s: s.t)
        return self._infos

    def snapshot(self, step: int | None = None, t: float | None = None, f_over_f0: float | None = None) -> Snapshot:
        """One snapshot: at `step` exactly, or the one nearest time `t`, or nearest the load
        f_y / f0 = `f_over_f0` (biaxial scenes; the earlier on ties). Exactly one of them."""
        given = [v is not None for v in (step, t, f_over_f0)]
        if sum(given) != 1:
            raise ValueError("snapshot(): give exactly one of step, t, f_over_f0")
        infos = self.snapshots
        if not infos:
            raise LookupError(f"{self.path}: no snapshots")
        if step is not None:
            hit = [s for s in infos if s.step == int(step)]
            if not hit:
                raise LookupError(f"{self.path}: no snapshot at step {step} (steps {infos[0].step} .. {infos[-1].step})")
            chosen = hit[0]
        elif t is not None:
            chosen = min(infos, key=lambda s: abs(s.t - t))
        else:
            f0 = float(self.scene["walls"]["f0"])
            chosen = min(infos, key=lambda s: abs(s.f_y / f0 - f_over_f0))
        return _snapshot(self._f["snapshots"][chosen.name])

    def event_states(self, row: int) -> tuple[Snapshot | None, Snapshot | None]:
        """The caught onset and peak states of precursor `row` (/event_states; contacts
        empty); (None, None) when the file has none for it."""
        g = self._f.get(f"event_states/{row:06d}")
        if g is None:
            return None, None
        return (_snapshot(g["onset"]) if "onset" in g else None, _snapshot(g["peak"]) if "peak" in g else None)


def open(path: str) -> Run:  # noqa: A001 - the module's entry point, as h5py.File
    """Opens a run file for reading."""
    return Run(path)
