#!/usr/bin/env python3
"""Tile a periodic LAMMPS data file (write_data, atom_style sphere, 2D) k x k times.

    bench/tile_lammps_data.py IN.data K OUT.data

The tiled packing is periodic again (a copy of the box in each of k x k cells, the box k times
wider and higher), so a jammed packing stays jammed at the same pressure and packing fraction
with k^2 times the disks. Atom ids become 1 .. k^2 N in the order tile by tile, each tile's
atoms in the input's id order; image flags are set to 0; velocities are copied when present.
"""
import sys


def read(path):
    lines = open(path).read().split("\n")
    box, atoms, vels, section = {}, [], [], None
    for n, raw in enumerate(lines[1:], start=2):
        text = raw.split("#")[0].strip()
        if not text:
            continue
        if text[0].isalpha():
            section = text
            continue
        t = text.split()
        if section is None:
            if len(t) == 4 and t[2] in ("xlo", "ylo", "zlo"):
                box[t[2][0]] = (float(t[0]), float(t[1]))
        elif section == "Atoms":
            if len(t) not in (7, 10):
                sys.exit(f"{path}:{n}: an Atoms line with {len(t)} values: expected 7 or 10 (atom_style sphere)")
            atoms.append(t[:7])
        elif section == "Velocities":
            vels.append(t)
    if "x" not in box or "y" not in box or not atoms:
        sys.exit(f"{path}: expected xlo xhi, ylo yhi and an Atoms section")
    atoms.sort(key=lambda a: int(a[0]))
    vel = {v[0]: v[1:] for v in vels}
    return box, atoms, vel


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    src, k, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    if k < 1:
        sys.exit("K must be >= 1")
    box, atoms, vel = read(src)
    (xlo, xhi), (ylo, yhi) = box["x"], box["y"]
    lx, ly = xhi - xlo, yhi - ylo
    zlo, zhi = box.get("z", (-0.5, 0.5))
    n = len(atoms)
    with open(out, "w") as f:
        f.write(f"LAMMPS data file: {src} tiled {k}x{k} by bench/tile_lammps_data.py\n\n")
        f.write(f"{n * k * k} atoms\n1 atom types\n\n")
        f.write(f"{xlo!r} {xlo + k * lx!r} xlo xhi\n{ylo!r} {ylo + k * ly!r} ylo yhi\n{zlo!r} {zhi!r} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for ty in range(k):
            for tx in range(k):
                base = (ty * k + tx) * n
                for i, a in enumerate(atoms):
                    x = float(a[4]) + tx * lx
                    y = float(a[5]) + ty * ly
                    f.write(f"{base + i + 1} {a[1]} {a[2]} {a[3]} {x!r} {y!r} {a[6]} 0 0 0\n")
        if vel:
            f.write("\nVelocities\n\n")
            for t in range(k * k):
                for i, a in enumerate(atoms):
                    f.write(f"{t * n + i + 1} {' '.join(vel[a[0]])}\n")


if __name__ == "__main__":
    main()
