#!/usr/bin/python3
"""Which HDF5 filters to store snapshots with: copies every snapshot of a run file into an
in-memory HDF5 file (no disk: the journal holds a commit in memory too) with each candidate
filter pipeline, chunked as the recorder chunks them (min(rows, 16384) rows a chunk, a
Fletcher-32 checksum a chunk, last in the pipeline), and prints per pipeline the stored bytes,
the ratio raw/stored and the median write time of one snapshot (h5py's per-call overhead is
the same in every pipeline: compare with `none`). Also the share of each dataset in the raw
and the stored bytes of the chosen pipeline.

    bench/snapshot_filters.py RUN.h5 [MAX_SNAPSHOTS]     (MAX_SNAPSHOTS default: all)
"""
import statistics
import sys
import time

import h5py
import numpy as np

PIPELINES = [  # name, h5py create_dataset keywords (besides chunks and fletcher32)
    ("none", {}),
    ("deflate1", dict(compression="gzip", compression_opts=1)),
    ("shuffle+deflate1", dict(shuffle=True, compression="gzip", compression_opts=1)),
    ("shuffle+deflate4", dict(shuffle=True, compression="gzip", compression_opts=4)),
    ("shuffle+deflate6", dict(shuffle=True, compression="gzip", compression_opts=6)),
    ("shuffle+deflate9", dict(shuffle=True, compression="gzip", compression_opts=9)),
    ("shuffle+szip", dict(shuffle=True, compression="szip", compression_opts=("nn", 32))),
]
CHOSEN = "shuffle+deflate4"


def snapshots(path, limit):
    with h5py.File(path, "r", locking=False) as f:
        names = sorted(f["snapshots"])[:limit]
        for n in names:
            g = f["snapshots"][n]
            yield {k: g[k][()] for k in g if isinstance(g[k], h5py.Dataset)}


def write(group, arrays, kw):
    for name, a in arrays.items():
        rows = a.shape[0]
        chunks = (max(1, min(rows, 16384)),) + a.shape[1:]
        if a.size < 32:  # szip needs a block (32 values) a chunk; tiny sets (walls) cost nothing anyway
            group.create_dataset(name, data=a, chunks=chunks, maxshape=(None,) + a.shape[1:], fletcher32=True)
            continue
        group.create_dataset(name, data=a, chunks=chunks, maxshape=(None,) + a.shape[1:], fletcher32=True, **kw)


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    path = sys.argv[1]
    limit = int(sys.argv[2]) if len(sys.argv) > 2 else None
    snaps = list(snapshots(path, limit))
    raw = sum(a.nbytes for s in snaps for a in s.values())
    print(f"# {path}: {len(snaps)} snapshots, {raw / 1e6:.2f} MB raw "
          f"({raw / len(snaps) / 1e3:.1f} kB each), HDF5 {h5py.version.hdf5_version}")
    print(f"{'pipeline':<18} {'stored MB':>10} {'raw/stored':>10} {'ms/snapshot':>12}")
    per_set = {}
    for name, kw in PIPELINES:
        times = []
        with h5py.File(f"{name}.h5", "w", driver="core", backing_store=False, libver=("v110", "v110")) as f:
            top = f.create_group("snapshots")
            for k, s in enumerate(snaps):
                t0 = time.perf_counter()
                write(top.create_group(f"{k:010d}"), s, kw)
                f.flush()
                times.append(time.perf_counter() - t0)
            stored = 0
            for g in top.values():
                for dn, d in g.items():
                    b = d.id.get_storage_size()
                    stored += b
                    if name == CHOSEN:
                        r, st = per_set.get(dn, (0, 0))
                        per_set[dn] = (r + d.nbytes, st + b)
        print(f"{name:<18} {stored / 1e6:>10.2f} {raw / stored:>10.3f} {1e3 * statistics.median(times):>12.3f}")
    print(f"# per dataset with {CHOSEN}: raw kB, stored kB, raw/stored (all snapshots)")
    for dn, (r, st) in sorted(per_set.items(), key=lambda kv: -kv[1][0]):
        print(f"  {dn:<16} {r / 1e3:>10.0f} {st / 1e3:>10.0f} {r / max(st, 1):>8.2f}")


if __name__ == "__main__":
    main()
