#!/usr/bin/env python3
"""Speed against error for the fidelity knobs of a bubble case.

Runs one bubble case at a reference setting and at each variant, in the same command on the same
machine, and prints per variant: the wall time of the run, its particle-steps per second, and its
error against the reference on what the study measures: the main bubble's D_b(t) and C_b(t) (the
largest relative difference over the output times both runs have, up to the end of the reference's
K_be window and over the whole track), and each simulated K_be of the report (kbe.csv). The
variant's main bubble is the void that is where the reference's is (see main_track); where the
variant's own report fitted another void, its K_be is taken from `fluidbed report --track`. The reference is the finest setting you give (by default the scenario's own).

  bench/speed_error.py --scenario geldart-b-bubble --preset quick \\
      --variant drag10:coupling.drag_interval=10 \\
      --variant coarse:grid.nx=10,grid.ny=3,grid.nz=40,grid.hx=0.002,grid.hy=0.00166666667,grid.hz=0.002

Each run goes to OUT/<name> (the reference to OUT/reference); an existing run directory with a
kbe.csv is reused, so an interrupted table can be finished; a finished run elsewhere can be the
reference with --reference-dir (it is read, never run or overwritten). Variants may be run by
separate invocations at the same time (--runs-only, one --variant each, same --out); a last
invocation with all of them then only reads the runs and writes the table. Markdown goes to OUT/table.md.

With --restart CKPT every run continues from one checkpoint (the class's fluidized bed at t0, from
the prepare cache): the knobs then act on the injection and the rise only, from the same state.

  bench/speed_error.py --scenario geldart-b-bubble --out runs/kbe-knobs \
      --restart ~/.cache/fluidbed/geldart-b-bubble-fluidized-<key>.ckpt --set run.end_time=0.24 \
      --variant drag10:coupling.drag_interval=10
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import time


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = [h.split(" [")[0] for h in rows[0]]
    return [dict(zip(head, r)) for r in rows[1:]]


def num(s):
    try:
        return float(s)
    except ValueError:
        return math.nan


def tracks(run_dir, threshold):
    """id -> {time: record} of the voids at `threshold` (id 0 is the background)."""
    out = {}
    for r in read_csv(os.path.join(run_dir, "bubbles.csv")):
        if abs(num(r["threshold"]) - threshold) < 1e-12 and r["id"] != "0":
            out.setdefault(r["id"], {})[round(num(r["time"]), 9)] = r
    return out


def carrying(ts, tracer_fraction=0.01):
    """id -> records that carry tracer: C_b >= tracer_fraction x the largest C_b of the run."""
    c_max = max((num(r["c_b"]) for t in ts.values() for r in t.values() if math.isfinite(num(r["c_b"]))),
                default=0.0)
    c_min = tracer_fraction * c_max if c_max > 0 else -1.0
    return {k: n for k, n in ((k, sum(num(r["c_b"]) >= c_min for r in t.values())) for k, t in ts.items()) if n}


def main_track(run_dir, threshold, like=None):
    """(time -> record of the run's main bubble, id the report's rule picks).

    Without `like`: the report's rule (bubbles::main_track), the id with the most records that
    carry tracer. With `like` (the reference's main track): the void of this run that is the same
    bubble, i.e. the tracer-carrying id whose centroid is within a bubble diameter of the
    reference's at the most common output times. Two runs number their voids independently (a
    coarser run may resolve one more fluidization void first), so the report's rule alone may
    pick different bubbles in the two and compare them."""
    ts = tracks(run_dir, threshold)
    counts = carrying(ts)
    if not counts:
        return {}, None
    best = own = max(counts, key=lambda k: (counts[k], -int(k)))
    if like:
        def near(t, r):
            q = like[t]
            reach = max(num(q["d_b"]), num(r["d_b"]))
            return math.hypot(num(r["x"]) - num(q["x"]), num(r["z"]) - num(q["z"])) < reach
        score = {k: sum(near(t, r) for t, r in ts[k].items() if t in like) for k in counts}
        if max(score.values()) > 0:
            best = max(score, key=lambda k: (score[k], counts[k], -int(k)))
    return ts[best], own


def rel_diff(track, ref, column, t_end=math.inf):
    """Largest |track/ref - 1| of `column` over the output times both have, up to t_end."""
    common = [t for t in track if t in ref and t <= t_end + 1e-12]
    return max((abs(num(track[t][column]) / num(ref[t][column]) - 1) for t in common
                if num(ref[t][column]) > 0), default=math.nan)


def window_end(run_dir, threshold):
    path = os.path.join(run_dir, "kbe.csv")
    if not os.path.exists(path):
        return math.nan
    ends = [num(r["window_end"]) for r in read_csv(path) if abs(num(r["threshold"]) - threshold) < 1e-12]
    return ends[0] if ends else math.nan


def window(run_dir, threshold, name="kbe.csv"):
    """(begin, end) of the run's own K_be window at `threshold` (NaN, NaN without one)."""
    path = os.path.join(run_dir, name)
    rows = [r for r in read_csv(path) if abs(num(r["threshold"]) - threshold) < 1e-12] \
        if os.path.exists(path) else []
    return (num(rows[0]["window_begin"]), num(rows[0]["window_end"])) if rows else (math.nan, math.nan)


def kbe_on_window(run_dir, track, threshold, t_begin, t_end):
    """(integral, local vs bulk) K_be [1/s] of `track` over [t_begin, t_end], by the report's own
    formulas (systems/bubbles/mass_transfer.hpp): the least-squares slope of ln(C_b D_b^exponent),
    and the time average of -(dN/dt) / (1000 (C_b - C_e) V_g) by centred differences, weights
    (t_{i+1} - t_{i-1}) / 2. Every run of a table is then read over the reference's window: the
    window rule (detachment to the first of top, shrink, surface) can end a run's own window much
    earlier over a few per cent of D_b, and the K_be of two windows then differ by the window."""
    meta = os.path.join(run_dir, "bubble_analysis.toml")
    exponent = 3.0 if os.path.exists(meta) and 'mode = "full-3d"' in open(meta).read() else 2.0
    c_e = {round(num(r["time"]), 9): num(r["c_e"]) for r in
           read_csv(os.path.join(run_dir, "bubble_steps.csv"))
           if abs(num(r["threshold"]) - threshold) < 1e-12}
    ts = sorted(track)
    win = [t for t in ts if t_begin - 1e-12 <= t <= t_end + 1e-12]
    if len(win) < 3:
        return math.nan, math.nan
    y = [math.log(num(track[t]["c_b"])) + exponent * math.log(num(track[t]["d_b"])) for t in win]
    tm, ym = sum(win) / len(win), sum(y) / len(y)
    k_int = -sum((t - tm) * (v - ym) for t, v in zip(win, y)) / sum((t - tm) ** 2 for t in win)
    s_w = s_k = 0.0
    for i, t in enumerate(ts):
        if not (t_begin - 1e-12 <= t <= t_end + 1e-12) or i == 0 or i + 1 == len(ts):
            continue
        a, b = ts[i - 1], ts[i + 1]
        dn = (num(track[b]["content"]) - num(track[a]["content"])) / (b - a)
        r = track[t]
        k = -dn / (1000.0 * (num(r["c_b"]) - c_e.get(t, math.nan)) * num(r["gas_volume"]))
        s_w += 0.5 * (b - a)
        s_k += 0.5 * (b - a) * k
    return k_int, (s_k / s_w if s_w > 0 else math.nan)


def kbe(run_dir, name="kbe.csv"):
    path = os.path.join(run_dir, name)
    return {(num(r["threshold"]), r["method"]): num(r["k_be"]) for r in read_csv(path)} if os.path.exists(path) else {}


def own_bed(sets):
    """Whether a variant's settings change the grid (or the nozzle cells on it)."""
    return any(kv.split("=", 1)[0].startswith(("grid.", "nozzle.")) for kv in sets)


def run(a, name, sets):
    out = os.path.join(a.out, name)
    log = os.path.join(a.out, name + ".log")
    if name == "reference" and a.reference_dir:
        out, log = a.reference_dir, a.reference_log or os.path.join(a.reference_dir, "log.txt")
        if not os.path.exists(os.path.join(out, "kbe.csv")):
            sys.exit(f"--reference-dir {out}: no kbe.csv there (is the run finished?)")
        print(f"reference: {out} (not run here)", file=sys.stderr)
    elif os.path.exists(os.path.join(out, "kbe.csv")) and os.path.exists(log):
        print(f"{name}: reusing {out}", file=sys.stderr)
    elif os.path.islink(out) or (os.path.exists(out) and not os.path.exists(log)):
        # --overwrite would empty a directory this script did not make (a link to a run in
        # progress, say): refuse instead.
        sys.exit(f"{name}: {out} exists but is not a finished run of this table; "
                 "remove it, or give an existing run with --reference-dir")
    else:
        cmd = [a.fluidbed, "run", a.scenario, "--out", out, "--overwrite", "--threads", str(a.threads)]
        if a.restart and own_bed(sets):
            # A checkpoint cannot be loaded into another grid: this variant fluidizes its own bed
            # from the settled one (the prepare cache keys that by the box, not the grid, so a
            # cached settled bed of the same build and box is reused). Its parameters are the
            # scenario's (with --preset only when given) and the --set of every run: give
            # fluidize.time and fluidize.check_time as the restart's bed had them.
            print(f"{name}: changes the grid, so it is prepared and fluidized on its own grid "
                  "instead of continuing from --restart", file=sys.stderr)
            if a.preset_given:
                cmd += ["--preset", a.preset]
        elif a.restart:
            # The parameters are the checkpoint's; the variant's --set applies from its time on.
            cmd += ["--restart", a.restart]
        elif a.preset:
            cmd += ["--preset", a.preset]
        all_sets = list(a.set) + sets
        if all_sets:
            cmd += ["--set"] + all_sets
        print(f"{name}: {' '.join(cmd)}", file=sys.stderr)
        t0 = time.time()
        with open(log, "w") as f:
            rc = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
        if rc != 0:
            sys.exit(f"{name}: fluidbed exited with {rc}; see {log}")
        print(f"{name}: {time.time() - t0:.1f} s", file=sys.stderr)
    # The coupled run's own timing line (the settling of an uncached bed is not counted).
    wall, rate = math.nan, math.nan
    with open(log) as f:
        for line in f:
            m = re.search(r"(\d+) steps in ([0-9.]+) s wall \(([0-9.e+]+) particle-steps/s\)", line)
            if m:
                wall, rate = float(m.group(2)), float(m.group(3))
    return out, wall, rate


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fluidbed", default="build/fluidbed")
    ap.add_argument("--scenario", default="geldart-b-bubble")
    ap.add_argument("--preset", default=None, help="preset of every run (default: quick; with "
                    "--restart: none, the checkpoint holds the parameters, and a grid variant gets "
                    "the scenario's defaults unless --preset is given)")
    ap.add_argument("--set", action="append", default=[], help="key=value for every run")
    ap.add_argument("--reference", default="", help="comma-separated key=value of the reference run")
    ap.add_argument("--reference-dir", default="", help="a finished run to use as the reference "
                    "(not run, never overwritten); its timing line is read from --reference-log")
    ap.add_argument("--reference-log", default="", help="the log of --reference-dir (default DIR/log.txt)")
    ap.add_argument("--variant", action="append", default=[], help="name:key=value,key=value")
    ap.add_argument("--runs-only", action="store_true", help="run the variants, make no table "
                    "(for invocations side by side; the reference may still be running)")
    ap.add_argument("--restart", default="", help="start every run from this checkpoint (e.g. the "
                    "class's cached fluidized bed at t0) instead of preparing it: the knobs then act "
                    "from that state on, so every run shares the bed and the fluidization, and a "
                    "knob that changes the settled bed's key does not re-settle it (--preset is "
                    "ignored: the checkpoint holds the parameters). A variant that sets grid.* or "
                    "nozzle.* cannot continue from it: it is fluidized on its own grid from the "
                    "cached settled bed, and its wall time includes that fluidization")
    ap.add_argument("--threshold", type=float, default=0.85)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="bench-speed-error")
    a = ap.parse_args()
    a.preset_given = a.preset is not None
    if a.preset is None:
        a.preset = "quick"
    os.makedirs(a.out, exist_ok=True)
    split = lambda s: [x for x in s.split(",") if x]
    if a.runs_only:
        for v in a.variant:
            name, _, sets = v.partition(":")
            run(a, name, split(sets))
        return
    ref_dir, ref_wall, ref_rate = run(a, "reference", split(a.reference))
    ref_track, ref_k = main_track(ref_dir, a.threshold)[0], kbe(ref_dir)
    t_w = window_end(ref_dir, a.threshold)
    methods = [m for (t, m) in ref_k if abs(t - a.threshold) < 1e-12 and m.startswith("simulated")]
    head = ["variant", "settings", "wall [s]", "particle-steps/s", "main void (id)",
            f"D_b(t) to {t_w:.3g} s", f"C_b(t) to {t_w:.3g} s", "D_b(t) whole track", "C_b(t) whole track"]
    head += [f"{m.replace('simulated, ', '')}: K_be [1/s] (rel. error)" for m in methods]
    ref_win = window(ref_dir, a.threshold)
    ref_fixed = kbe_on_window(ref_dir, ref_track, a.threshold, *ref_win)
    head += ["own window [s]", f"integral K_be on {ref_win[0]:.3g}-{ref_win[1]:.3g} s",
             f"local vs bulk K_be on {ref_win[0]:.3g}-{ref_win[1]:.3g} s"]
    rows = []
    for v in [f"reference:{a.reference}"] + a.variant:
        name, _, sets = v.partition(":")
        d, wall, rate = (ref_dir, ref_wall, ref_rate) if name == "reference" else run(a, name, split(sets))
        (track, own), k = main_track(d, a.threshold, like=ref_track), kbe(d)
        kfile = "kbe.csv"
        tid = next(iter(track.values()))["id"] if track else "-"
        if track and tid != own:
            # The run's report fitted K_be on another void: report this one (fluidbed report
            # --track writes kbe-track<N>.csv beside the run's own kbe.csv).
            subprocess.run([a.fluidbed, "report", d, "--track", tid], check=True,
                           stdout=subprocess.DEVNULL)
            kfile = f"kbe-track{tid}.csv"
            k = kbe(d, kfile)
            tid += " (report: " + own + ")"
        errs = [rel_diff(track, ref_track, c, e) for e in (t_w, math.inf) for c in ("d_b", "c_b")]
        row = [name, sets or "(reference)", f"{wall:.1f}", f"{rate:.3g}", tid] + [f"{e:.3g}" for e in errs]
        for m in methods:
            kv, kr = k.get((a.threshold, m), math.nan), ref_k.get((a.threshold, m), math.nan)
            row.append(f"{kv:.4g} ({kv / kr - 1:+.2%})" if kr == kr and kr != 0 and kv == kv else f"{kv:.4g}")
        w_own = window(d, a.threshold, kfile)
        row.append(f"{w_own[0]:.3g}-{w_own[1]:.3g}")
        for kv, kr in zip(kbe_on_window(d, track, a.threshold, *ref_win), ref_fixed):
            row.append(f"{kv:.4g} ({kv / kr - 1:+.2%})" if kr == kr and kr != 0 and kv == kv else f"{kv:.4g}")
        rows.append(row)
    table = "| " + " | ".join(head) + " |\n|" + "---|" * len(head) + "\n"
    table += "".join("| " + " | ".join(r) + " |\n" for r in rows)
    print(table)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(f"`{a.scenario}`" + (f" --restart {a.restart}" if a.restart else
                                      f" --preset {a.preset}" if a.preset else "") +
                f", threshold {a.threshold}, {a.threads} threads; errors against the reference run.\n\n" + table)


if __name__ == "__main__":
    main()
