#!/usr/bin/env python3
"""Cost against problem size and threads, with the fitted growth exponent.

Runs `fluidbed bench SCENARIO --set KEY=N --threads T --json ...` for every N and T, reads the JSON
each run writes (commit, machine, per-system table), fits log(wall per step) = a + p log(N) by least
squares per thread count, and prints the table and the exponent p (p = 1 is linear scaling). With
gnuplot installed it also writes scaling.png.

  bench/scaling.py --scenario settle-bed --key particles.count --sizes 10000,30000,100000,300000,1000000 \
      --scale box.width=0.04@72500 --threads 1,2 --steps 200 --set class=geldart-b

--scale KEY=VALUE@N sets KEY to VALUE x size / N for each size: above, the box widens with the
particle count (the class's 72 500 particles fill a 0.04 m wide box 4 cm deep), so the bed keeps
its height and depth, i.e. its shape per unit width, instead of piling up in a fixed box.

That measures a pour, which has no contacts for its first ~0.1 s. For the cost of a settled bed,
--tile-data FILE widens a settled bed (a LAMMPS data file, e.g. the peers' B bed) to each size
with bench/tile_bed.py and runs the scenario from it (`--set init.lammps_data=...`; --key is then
not needed):

  bench/scaling.py --scenario settle-bed --tile-data /tmp/fluidbed-peers/b_N72500_s12345.settled.data \
      --sizes 10000,30000,72500,300000,1000000 --threads 1,2 --steps 100 --set settle.min_time=1e3
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import tile_bed


def fit(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    n = len(lx)
    mx, my = sum(lx) / n, sum(ly) / n
    sxx = sum((a - mx) ** 2 for a in lx)
    sxy = sum((a - mx) * (b - my) for a, b in zip(lx, ly))
    p = sxy / sxx if sxx > 0 else float("nan")
    return p, my - p * mx


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fluidbed", default="build/fluidbed")
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--key", help="parameter that sets the particle count (not with --tile-data)")
    ap.add_argument("--tile-data", metavar="FILE",
                    help="settled bed (LAMMPS data) to widen to each size (bench/tile_bed.py)")
    ap.add_argument("--sizes", required=True)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--preset", default="")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--scale", action="append", default=[], metavar="KEY=VALUE@N",
                    help="KEY = VALUE x size / N for each size (e.g. box.width=0.04@72500)")
    ap.add_argument("--out", default="bench-scaling")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if bool(a.key) == bool(a.tile_data):
        sys.exit("give one of --key and --tile-data")
    sizes = [int(s) for s in a.sizes.split(",")]
    beds = {}
    if a.tile_data:
        for n in sizes:
            beds[n] = os.path.join(a.out, f"bed_N{n}.data")
            if not os.path.exists(beds[n]):
                w = tile_bed.make(a.tile_data, n, beds[n])
                print(f"{beds[n]}: {n} spheres, box {w:.6g} m wide", flush=True)
    threads = [int(t) for t in a.threads.split(",")]
    rows = []
    for t in threads:
        for n in sizes:
            js = os.path.join(a.out, f"n{n}_t{t}.json")
            cmd = [a.fluidbed, "bench", a.scenario, "--steps", str(a.steps), "--warmup", str(a.warmup),
                   "--threads", str(t), "--json", js, "--set",
                   f"init.lammps_data={beds[n]}" if a.tile_data else f"{a.key}={n}"]
            if a.preset:
                cmd += ["--preset", a.preset]
            for s in a.set:
                cmd += ["--set", s]
            for s in a.scale:
                key, _, rest = s.partition("=")
                value, _, ref = rest.partition("@")
                if not (key and value and ref):
                    sys.exit(f"--scale {s}: expected KEY=VALUE@N")
                cmd += ["--set", f"{key}={float(value) * n / float(ref):.17g}"]
            print("+", " ".join(cmd), flush=True)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            with open(js) as f:
                j = json.load(f)
            rows.append((t, j["particles"], j["wall_s"] / j["steps"], j["particle_steps_per_s"],
                         j["peak_rss_mib"], j["commit"]))
    print(f"\n{'threads':>7} {'particles':>10} {'s/step':>12} {'particle-steps/s':>17} {'RSS MiB':>9}")
    for r in rows:
        print(f"{r[0]:>7} {r[1]:>10} {r[2]:>12.4e} {r[3]:>17.4g} {r[4]:>9.1f}")
    with open(os.path.join(a.out, "scaling.dat"), "w") as f:
        for t in threads:
            sel = [r for r in rows if r[0] == t]
            p, _ = fit([r[1] for r in sel], [r[2] for r in sel])
            print(f"threads {t}: cost ~ N^{p:.3f}")
            f.write(f"# threads {t} exponent {p:.4f}\n")
            for r in sel:
                f.write(f"{r[1]} {r[2]}\n")
            f.write("\n\n")
    if shutil.which("gnuplot"):
        gp = os.path.join(a.out, "scaling.gp")
        with open(gp, "w") as f:
            f.write("set terminal pngcairo size 800,600\n" if _has_cairo() else "set terminal png size 800,600\n")
            f.write(f"set output '{os.path.join(a.out, 'scaling.png')}'\nset logscale xy\n"
                    "set xlabel 'particles'\nset ylabel 'wall time per step [s]'\nset key left\n")
            f.write("plot " + ", ".join(
                f"'{os.path.join(a.out, 'scaling.dat')}' index {i} with linespoints title '{t} thread(s)'"
                for i, t in enumerate(threads)) + "\n")
        subprocess.run(["gnuplot", gp], check=False)
        print("plot:", os.path.join(a.out, "scaling.png"))


def _has_cairo():
    r = subprocess.run(["gnuplot", "-e", "set terminal"], capture_output=True, text=True)
    return "pngcairo" in (r.stdout + r.stderr)


if __name__ == "__main__":
    sys.exit(main())
