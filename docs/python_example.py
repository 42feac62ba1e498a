"""The worked example of docs/python.md: read a run, plot M_s against f/f0, pick the first
precursor, and map the sliding contacts just before it.

    PYTHONPATH=python python3 docs/python_example.py runs/biaxial_small.h5 out/

(needs h5py, numpy and matplotlib: Debian python3-h5py python3-numpy python3-matplotlib)
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import grainscope

if __name__ == "__main__":
    RUN, OUT = sys.argv[1], sys.argv[2]
os.makedirs(OUT, exist_ok=True)

run = grainscope.open(RUN)
f0 = run.scene["walls"]["f0"]
s = run.series()                       # regular rows, in time order
loading = s["phase"] == 2              # the loading phase (docs/run-file.md, /series) ...
if "failure" in run.events:            # ... up to failure (after it the packing collapses)
    loading &= s["t"] <= run.events["failure"]["t"]
precursors = run.precursors()          # the detector's and the catalogue's columns, one row an event

# 1. M_s against f/f0, the precursors marked.
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(s["f_over_f0"][loading], s["sliding"][loading], lw=0.8, label="$M_s$")
if precursors is not None and len(precursors["t_start"]):
    ax.plot(precursors["f_over_f0"], precursors["sliding_before"], "v", color="C3", label="precursor onsets")
ax.set_xlabel("$f/f_0$")
ax.set_ylabel("sliding contacts $M_s$")
ax.legend()
fig.tight_layout()
fig.savefig(os.path.join(OUT, "ms_vs_load.png"), dpi=120)

# 2. The first precursor, and the snapshot just before its onset.
k = 0
first = {name: column[k] for name, column in precursors.items()}
# The epicentre is the catalogue's (files recorded before it have none: `grainscope events FILE`).
where = (first.get("x_epicentre", np.nan), first.get("y_epicentre", np.nan))
print(f"first precursor: t = {first['t_start']:.4f} .. {first['t_end']:.4f}, f/f0 = {first['f_over_f0']:.4f}, "
      f"M_s {first['sliding_before']:.0f} -> {first['sliding_min']:.0f}, epicentre ({where[0]:.3f}, {where[1]:.3f})")
before = [i for i in run.snapshots if i.t <= first["t_start"] and not i.stop][-1]
snap = run.snapshot(step=before.step)

# 3. Its sliding contacts: a map of the contact points, sliding ones in red.
c = snap.contacts
fig, ax = plt.subplots(figsize=(5, 5))
ax.scatter(snap.x[:, 0], snap.x[:, 1], s=2, color="0.8")
ax.scatter(c["point"][~snap.sliding(), 0], c["point"][~snap.sliding(), 1], s=1, color="0.3", label="C")
ax.scatter(c["point"][snap.sliding(), 0], c["point"][snap.sliding(), 1], s=4, color="C3", label="S")
if np.isfinite(where[0]):
    ax.plot(*where, "x", color="k", ms=10, label="epicentre")
ax.set_aspect("equal")
ax.set_title(f"t = {snap.t:.3f}: {int(snap.sliding().sum())} of {len(c['fn'])} contacts sliding")
ax.legend(loc="upper right", fontsize=7)
fig.tight_layout()
fig.savefig(os.path.join(OUT, "sliding_map.png"), dpi=120)
print(f"wrote {OUT}/ms_vs_load.png and {OUT}/sliding_map.png")
