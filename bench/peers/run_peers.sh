#!/usr/bin/env bash
# DEM speed comparison: LAMMPS and LIGGGHTS (and optionally fluidbed) on the settled study beds.
# See README.md.  bash + awk + python3 only.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

BEDS=both RANKS=1,2 STEPS=3000 WARMUP=1000 REPEATS=3 PARTICLES= OURS= DATA=
CACHE=/tmp/fluidbed-peers CODES=lammps,liggghts SEED=12345
SETTLE_ONLY=0 SETTLE_RANKS=2 SETTLE_G=10 SETTLE_DT=2e-6 SETTLE_E=0.3 VSTOP=1e-3
GT_FACTOR=1 CHUNK=2000 MAXCHUNKS=60 RELAX=2000 MAX_BUSY=0.25 WAIT_MAX=300 MIN_CPU=0.9 RETRIES=2
LMP=${LMP:-/usr/bin/lmp} LIGGGHTS=${LIGGGHTS:-/usr/bin/liggghts}

usage() {
  cat <<EOF
usage: $0 [--bed b|a|both] [--ranks 1|2|1,2] [--steps N] [--warmup N] [--repeats K]
          [--particles N] [--ours 'COMMAND'] [--data FILE] [--cache DIR] [--codes lammps,liggghts]
          [--seed S] [--settle-only] [--settle-ranks R] [--settle-g G] [--settle-dt DT]
          [--settle-e E] [--vstop V] [--maxchunks N] [--max-busy F] [--wait-max S] [--min-cpu F] [--retries N]
          [--gt-factor F] [--fluidbed BIN]
  --fluidbed BIN    time ours too, with the standard command: BIN bench settle-bed on the same
                    settled data file (init.lammps_data), class geldart-a/-b, the same warm-up and
                    timed steps, threads = ranks (shorthand for --ours, below)
  --ours 'COMMAND'  run after each peer; must print 'particle_steps_per_s: X'.  It gets the
                    environment FB_BED FB_DATA FB_RANKS FB_STEPS FB_WARMUP FB_PARTICLES, and the
                    placeholders {bed} {data} {ranks} {steps} {warmup} {particles} are substituted.
  --gt-factor F     scale gamma_t (default 1 = PEERS.md conversion; 0.5345 = SPEC's 2/7 form)
  --max-busy F      before each timed run wait (<= --wait-max s) until the CPUs are <= F busy
  --min-cpu F       a run whose ranks got less than F of their cores (CPU time / (wall * ranks),
                    /usr/bin/time around mpirun) was slowed by other work: it is retried up to
                    --retries N times and left out of the table unless no try was clean
  --data FILE       use this settled bed (e.g. fluidbed's own export) instead of settling one;
                    only with a single --bed.
defaults: --bed both --ranks 1,2 --steps 3000 --warmup 1000 --repeats 3 --cache /tmp/fluidbed-peers
EOF
}

while [ $# -gt 0 ]; do
  case "$1" in
    --bed) BEDS=$2; shift 2 ;;
    --ranks) RANKS=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --warmup) WARMUP=$2; shift 2 ;;
    --repeats) REPEATS=$2; shift 2 ;;
    --particles) PARTICLES=$2; shift 2 ;;
    --ours) OURS=$2; shift 2 ;;
    --fluidbed) OURS="$2 bench settle-bed --set init.lammps_data={data} --set class=geldart-{bed} --set settle.min_time=1e3 --set report.stats_every=\$((FB_WARMUP + FB_STEPS)) --steps {steps} --warmup {warmup} --threads {ranks}"; shift 2 ;;
    --data) DATA=$2; shift 2 ;;
    --cache) CACHE=$2; shift 2 ;;
    --codes) CODES=$2; shift 2 ;;
    --seed) SEED=$2; shift 2 ;;
    --settle-only) SETTLE_ONLY=1; shift ;;
    --settle-ranks) SETTLE_RANKS=$2; shift 2 ;;
    --settle-g) SETTLE_G=$2; shift 2 ;;
    --settle-dt) SETTLE_DT=$2; shift 2 ;;
    --settle-e) SETTLE_E=$2; shift 2 ;;
    --vstop) VSTOP=$2; shift 2 ;;
    --maxchunks) MAXCHUNKS=$2; shift 2 ;;
    --max-busy) MAX_BUSY=$2; shift 2 ;;
    --gt-factor) GT_FACTOR=$2; shift 2 ;;
    --min-cpu) MIN_CPU=$2; shift 2 ;;
    --retries) RETRIES=$2; shift 2 ;;
    --wait-max) WAIT_MAX=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "unknown option $1" >&2; usage >&2; exit 2 ;;
  esac
done
case "$BEDS" in both) BEDS="b a" ;; b|a) ;; *) echo "--bed b|a|both" >&2; exit 2 ;; esac
if [ -n "$DATA" ] && [ "$BEDS" = "b a" ]; then echo "--data needs a single --bed" >&2; exit 2; fi
RANKS=${RANKS//,/ }
CODES=${CODES//,/ }
mkdir -p "$CACHE/runs"
MB="python3 $HERE/make_bed.py"
RESULTS="$CACHE/runs/results.$(date +%Y%m%d-%H%M%S).$$.tsv"
: > "$RESULTS"

# ---------------------------------------------------------------- helpers
cpu_busy() {  # fraction of the machine busy over 1 s (nothing of ours runs at that moment)
  local a b
  a=($(head -1 /proc/stat)); sleep 1; b=($(head -1 /proc/stat))
  awk -v a="${a[*]}" -v b="${b[*]}" 'BEGIN{n=split(a,x," ");split(b,y," ");t=0;
       for(i=2;i<=n;i++)t+=y[i]-x[i]; idle=(y[5]-x[5])+(y[6]-x[6]);
       printf "%.2f", (t>0)?1-idle/t:0}'
}

wait_quiet() {  # wait (up to WAIT_MAX s) until other work leaves the CPUs; echo the busy fraction
  local t0=$SECONDS busy
  while :; do
    busy=$(cpu_busy)
    if awk -v b="$busy" -v m="$MAX_BUSY" 'BEGIN{exit !(b<=m)}'; then break; fi
    if [ $((SECONDS - t0)) -ge "$WAIT_MAX" ]; then echo "  (machine still ${busy} busy after ${WAIT_MAX}s; running anyway)" >&2; break; fi
    sleep 4
  done
  echo "$busy"
}

cpu_eff() {  # CPU time / (wall * ranks) from a /usr/bin/time -f "%e %U %S" file
  awk -v r="$2" 'NF==3 && $1+0>0 {e=($2+$3)/($1*r)} END{printf "%.2f", e+0}' "$1" 2>/dev/null || echo 0
}

settle_damping_vars() {  # -var SGN_PP ... for the settling restitution
  python3 -B - "$HERE" "$1" "$SETTLE_E" <<'EOF'
import sys; sys.path.insert(0, sys.argv[1]); import make_bed as m
p = dict(m.BEDS[sys.argv[2]]); p["en"] = p["et"] = float(sys.argv[3]); g = m.damping(p)
print("-var SGN_PP %.10g -var SGT_PP %.10g -var SGN_PW %.10g -var SGT_PW %.10g"
      % (g["gn_pp"], g["gt_pp"], g["gn_pw"], g["gt_pw"]))
EOF
}

model_vars() {
  echo "-var KN $KN -var KT $KT -var GN_PP $GN_PP -var GT_PP $GT_PP -var GN_PW $GN_PW" \
       "-var GT_PW $GT_PW -var MU $MU -var DT $DT -var SKIN $SKIN"
}

# parse a peer log: "psps X N M builds" from the run after TIMED_BEGIN
parse_log() {
  awk '/^TIMED_BEGIN/{t=1}
       t && /^Loop time of/ {X=$4; P=$6; N=$9; M=$12}
       t && /^Neighbor list builds/ {B=$5}
       t && /CPU use with/ {C=$1}
       END{ if (X>0) printf "%.6g %s %s %s %s %s %s\n", M*N/X, X, N, M, P, B, (C==""?"-":C); else print "FAIL" }' "$1"
}

# ---------------------------------------------------------------- beds
for bed in $BEDS; do
  n=${PARTICLES:-$( [ "$bed" = b ] && echo 72500 || echo 279000 )}
  tag="${bed}_N${n}_s${SEED}"
  if [ -n "$DATA" ]; then
    settled="$CACHE/${bed}_import_$(basename "$DATA" .data).data"
    $MB import "$DATA" -o "$settled" >/dev/null
  else
    settled="$CACHE/$tag.settled.data"
  fi
  eval "$($MB params --bed "$bed" --gt-factor "$GT_FACTOR" | sed 's/^/P_/')"
  KN=$P_KN KT=$P_KT GN_PP=$P_GN_PP GT_PP=$P_GT_PP GN_PW=$P_GN_PW GT_PW=$P_GT_PW MU=$P_MU DT=$P_DT SKIN=$P_SKIN
  echo "== bed $bed: $n spheres; d_mean $P_DMEAN m, d_max $P_DMAX m, rho $P_RHO"
  echo "   k_n $KN  k_t $KT N/m  mu $MU  dt $DT s  skin 0.2*d_max = $SKIN m  (t_coll,pp $P_TCOLL s)"
  echo "   e_n $P_EN -> zeta_n $P_ZETA_N ; e_t $P_ET -> zeta_t $P_ZETA_T"
  echo "   m_ref pp = $P_MREF_PP kg : gamma_n $GN_PP  gamma_t $GT_PP 1/s"
  echo "   m_ref pw = $P_MREF_PW kg : gamma_n $GN_PW  gamma_t $GT_PW 1/s  (wall: m_eff = m)"
  if [ ! -s "$settled" ]; then
    init="$CACHE/$tag.init.data"
    [ -s "$init" ] || $MB make --bed "$bed" --particles "$n" --seed "$SEED" -o "$init"
    echo "   settling (untimed, LAMMPS on $SETTLE_RANKS ranks): ${SETTLE_G} g and e=$SETTLE_E damping at dt $SETTLE_DT" \
         "until v_rms < $VSTOP m/s, then 1 g, then $RELAX steps of the real model; log $CACHE/$tag.settle.log"
    t0=$SECONDS
    mpirun -np "$SETTLE_RANKS" "$LMP" -in "$HERE/lammps_bed.in" -log "$CACHE/$tag.settle.log" -screen none \
      -var timed 0 -var data "$init" -var out "$CACHE/$tag.tmp" $(model_vars) \
      -var SG "$SETTLE_G" -var SDT "$SETTLE_DT" $(settle_damping_vars "$bed") \
      -var chunk "$CHUNK" -var maxchunks "$MAXCHUNKS" -var vstop "$VSTOP" -var relax "$RELAX"
    mv "$CACHE/$tag.tmp.data" "$settled"; mv "$CACHE/$tag.tmp.restart" "$CACHE/$tag.settled.restart"
    steps_done=$(awk '/^Loop time of/{s+=$9} END{print s}' "$CACHE/$tag.settle.log")
    echo "   settled in $((SECONDS - t0)) s wall, $steps_done steps;" \
         "$(grep -h '^SETTLE_[ABC]_DONE' "$CACHE/$tag.settle.log" | tr '\n' ' ')"
  else
    echo "   reusing settled bed $settled"
  fi
  echo "   $($MB stats "$settled")"
  [ "$SETTLE_ONLY" = 1 ] && continue

  # ------------------------------------------------------------ timed runs, alternating
  for r in $RANKS; do
    for rep in $(seq 1 "$REPEATS"); do
      for code in $CODES; do
        log="$CACHE/runs/${tag}_${code}_np${r}_rep${rep}.log"
        exe=$LMP; [ "$code" = liggghts ] && exe=$LIGGGHTS
        for try in $(seq 0 "$RETRIES"); do
          busy=$(wait_quiet)
          /usr/bin/time -f "%e %U %S" -o "$log.time" \
            mpirun -np "$r" "$exe" -in "$HERE/${code}_bed.in" -log "$log" -screen none \
            -var timed 1 -var data "$settled" $(model_vars) -var warmup "$WARMUP" -var steps "$STEPS" \
            > "$log.out" 2>&1 || true
          cpu=$(cpu_eff "$log.time" "$r")
          res=$(parse_log "$log")
          clean=$(awk -v c="$cpu" -v m="$MIN_CPU" 'BEGIN{print (c>=m)?"clean":"contended"}')
          echo "   $bed $code np$r rep$rep try$try: $res cpu $cpu $clean (busy before $busy)"
          echo "$bed $code $r $rep $res $busy $cpu $clean" >> "$RESULTS"
          [ "$clean" = clean ] && break
        done
      done
      if [ -n "$OURS" ]; then
        cmd=$OURS
        cmd=${cmd//\{bed\}/$bed}; cmd=${cmd//\{data\}/$settled}; cmd=${cmd//\{ranks\}/$r}
        cmd=${cmd//\{steps\}/$STEPS}; cmd=${cmd//\{warmup\}/$WARMUP}; cmd=${cmd//\{particles\}/$n}
        log="$CACHE/runs/${tag}_ours_np${r}_rep${rep}.log"
        for try in $(seq 0 "$RETRIES"); do
          busy=$(wait_quiet)
          FB_BED=$bed FB_DATA=$settled FB_RANKS=$r FB_STEPS=$STEPS FB_WARMUP=$WARMUP FB_PARTICLES=$n \
            /usr/bin/time -f "%e %U %S" -o "$log.time" bash -c "$cmd" > "$log" 2>&1 || true
          cpu=$(cpu_eff "$log.time" "$r")
          clean=$(awk -v c="$cpu" -v m="$MIN_CPU" 'BEGIN{print (c>=m)?"clean":"contended"}')
          x=$(awk '{for(i=1;i<NF;i++) if($i=="particle_steps_per_s:") v=$(i+1)} END{print (v==""?"FAIL":v)}' "$log")
          echo "   $bed ours np$r rep$rep try$try: $x cpu $cpu $clean (busy before $busy)"
          if [ "$x" = FAIL ]; then echo "$bed ours $r $rep FAIL $busy $cpu $clean" >> "$RESULTS"
          else nb=$(awk '/neighbour rebuilds/{for(i=1;i<NF;i++) if($i=="rebuilds"){v=$(i+1)}} END{print (v==""?"-":v)}' "$log")
               echo "$bed ours $r $rep $x - $STEPS $n $r $nb - $busy $cpu $clean" >> "$RESULTS"; fi
          [ "$clean" = clean ] && break
        done
      fi
    done
  done
done
[ "$SETTLE_ONLY" = 1 ] && exit 0

# ---------------------------------------------------------------- table
echo
echo "results: $RESULTS  (logs in $CACHE/runs/)"
python3 - "$RESULTS" "$STEPS" "$WARMUP" <<'EOF'
import sys, statistics as st
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
groups, order = {}, []
for w in rows:
    key = (w[0], w[1], int(w[2]))
    if key not in groups:
        groups[key] = []; order.append(key)
    if w[4] != "FAIL":
        share = float(w[10].rstrip("%")) / 100 if w[10] not in ("-", "") else float(w[12])
        groups[key].append((int(w[3]), float(w[4]), w[9], share, w[13] == "clean"))
for key in order:  # keep the clean tries; if a repeat has none, keep its last try
    byrep = {}
    for t in groups[key]:
        byrep.setdefault(t[0], []).append(t)
    kept = []
    for rep, ts in sorted(byrep.items()):
        c = [t for t in ts if t[4]]
        kept.append(c[-1] if c else ts[-1])
    groups[key] = kept
print("timed steps %s after %s warm-up steps; particle-steps/s = atoms*steps/loop time" % (sys.argv[2], sys.argv[3]))
hdr = "%-4s %-9s %5s %10s %10s %10s %3s %5s %5s %10s %8s %9s %9s" % ("bed", "code", "ranks", "median", "min", "max",
      "n", "dirty", "cpu", "median/cpu", "nbuilds", "ours/peer", "(paired)")
print(hdr); print("-" * len(hdr))
for key in order:
    v = groups[key]
    if not v:
        print("%-4s %-9s %5d  all runs failed" % key); continue
    x = [t[1] for t in v]
    nb = [t[2] for t in v if t[2] not in ("-", "")]
    ratio = paired = ""
    ours = groups.get((key[0], "ours", key[2]))
    if ours and key[1] != "ours":
        ratio = "%.3f" % (st.median([t[1] for t in ours]) / st.median(x))
        peer = {t[0]: t[1] for t in v}
        pr = [t[1] / peer[t[0]] for t in ours if t[0] in peer]
        paired = "%.3f" % st.median(pr) if pr else ""
    dirty = sum(1 for t in v if not t[4])
    cpu = st.median([t[3] for t in v])
    norm = st.median([t[1] / t[3] for t in v if t[3] > 0]) if any(t[3] > 0 for t in v) else 0
    print("%-4s %-9s %5d %10.4g %10.4g %10.4g %3d %5d %5.2f %10.4g %8s %9s %9s" % (key[0], key[1], key[2], st.median(x),
          min(x), max(x), len(x), dirty, cpu, norm, "/".join(nb) if nb else "-", ratio, paired))
print("dirty = repeats whose every try ran with CPU share < min-cpu (other work on the machine); cpu = median CPU")
print("share of the kept runs (LAMMPS: its '% CPU use' of the timed loop; others: /usr/bin/time over the run);")
print("median/cpu = median of rate/share, a rough estimate of the unloaded rate when the machine was shared")
EOF
