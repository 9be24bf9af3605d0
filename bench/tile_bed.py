#!/usr/bin/env python3
"""Widen a settled bed to any particle count by tiling it along x: a contact-rich bench workload.

Reads a LAMMPS data file of spheres (atom_style sphere: id type diameter density x y z ...; the
peers' settled beds of bench/peers are such files), lays copies of it side by side along x (copy k
shifted by k box widths), and keeps the spheres that lie wholly inside x < X, where X is the
smallest width that holds the requested count. The new box is X wide, as deep and as high as the
original: the bed keeps its height, depth and packing, and only its width changes, so the cost per
particle of a settled bed can be measured from 10^4 to 10^6 particles (bench/scaling.py
--tile-data). A pour (`settle-bed` from a new bed) has no contacts for its first ~0.1 s and
would measure the free flight instead.

Seams: the spheres next to a side wall touch it with the wall overlap of the settled bed (up to
~2e-7 m in the peers' B bed, 0.04 % of d_p), so at a seam two copies overlap by at most twice
that: a light contact, nothing like a jump in the force. The seam is a plane of looser packing,
as at a wall (one per 4 cm of width for the Geldart-B bed). The cut at X drops the spheres it
would cut: the new right wall has the same kind of gap. Velocities are not written (a settled
bed is at rest).

  bench/tile_bed.py /tmp/fluidbed-peers/b_N72500_s12345.settled.data 290000 b_N290000.data
"""
import argparse
import sys


def read_spheres(path):
    """Box (lo, hi per axis) and the spheres (diameter, density, x, y, z) of a LAMMPS data file."""
    box = {}
    spheres = []
    with open(path) as f:
        lines = f.read().splitlines()
    i = 0
    while i < len(lines):
        words = lines[i].split()
        if len(words) >= 4 and words[2:4] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            box[words[2][0]] = (float(words[0]), float(words[1]))
        if words and words[0] == "Atoms":
            if len(words) > 2 and words[2] != "sphere":
                sys.exit(f"{path}: atom style {words[2]}, expected sphere")
            i += 2  # the blank line after the header
            while i < len(lines) and lines[i].strip():
                w = lines[i].split()
                spheres.append((float(w[2]), float(w[3]), float(w[4]), float(w[5]), float(w[6])))
                i += 1
            break
        i += 1
    if set(box) != {"x", "y", "z"} or not spheres:
        sys.exit(f"{path}: no box or no Atoms section")
    return box, spheres


def tile(box, spheres, count):
    """The spheres of copies along x that lie wholly inside the narrowest box holding `count`."""
    x0, x1 = box["x"]
    width = x1 - x0
    if count <= 0:
        sys.exit(f"count {count}: must be > 0")
    copies = 1
    while copies * len(spheres) < count:
        copies += 1
    # Every sphere of every copy with its right edge; keep the `count` with the smallest edges.
    placed = []
    for k in range(copies):
        for d, rho, x, y, z in spheres:
            placed.append((x + k * width + 0.5 * d, (d, rho, x + k * width, y, z)))
    placed.sort(key=lambda p: p[0])
    kept = [p[1] for p in placed[:count]]
    x_cut = placed[count - 1][0]
    return (x0, x_cut), kept


def write_data(path, box_x, box, spheres, source):
    with open(path, "w") as f:
        f.write(f"LAMMPS data file: {source} tiled along x to {len(spheres)} spheres "
                "(bench/tile_bed.py)\n\n")
        f.write(f"{len(spheres)} atoms\n1 atom types\n\n")
        f.write(f"{box_x[0]:.17g} {box_x[1]:.17g} xlo xhi\n")
        f.write(f"{box['y'][0]:.17g} {box['y'][1]:.17g} ylo yhi\n")
        f.write(f"{box['z'][0]:.17g} {box['z'][1]:.17g} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for n, (d, rho, x, y, z) in enumerate(spheres, start=1):
            f.write(f"{n} 1 {d:.17g} {rho:.17g} {x:.17g} {y:.17g} {z:.17g} 0 0 0\n")


def make(source, count, out):
    box, spheres = read_spheres(source)
    box_x, kept = tile(box, spheres, count)
    write_data(out, box_x, box, kept, source)
    return box_x[1] - box_x[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("source", help="LAMMPS data file of a settled bed (atom_style sphere)")
    ap.add_argument("count", type=int, help="spheres in the tiled bed")
    ap.add_argument("out", help="LAMMPS data file to write")
    a = ap.parse_args()
    width = make(a.source, a.count, a.out)
    print(f"{a.out}: {a.count} spheres, box {width:.6g} m wide")


if __name__ == "__main__":
    sys.exit(main())
