#!/bin/bash
# Whole-clip retargeting speed as a user sees it (`meshret retarget`, file to file): the shipped
# model alone, the model + refinement (the default), and Copy + refinement, onto each target, in
# interleaved rounds so that a drift of the machine reaches every method alike. Prints the
# frames/s that `retarget` reports (its retargeting alone, without loading the files), as the
# median of the rounds and their range, and the CPU that other processes used meanwhile (from
# /proc/stat: all busy time minus this script's children). Asserts nothing.
#
#   bench/run_retarget_speed.sh [DATA] [ROUNDS] [THREADS]
#       DATA     ../shared/data/mixamo (default)
#       ROUNDS   3 (default)
#       THREADS  2 (default, OMP_NUM_THREADS)
#   MESHRET_BINS="before=/old/build/bin/meshret after=build/bin/meshret" compares builds: each
#   round runs every build in turn, and the table's method column names the build. A build
#   finds its shipped model beside itself (its tree's models/). Default: build/bin/meshret.
#
# The clip is Mousey's Macarena_Dance (494 frames at 30 fps), onto Ortiz, Castle_Guard and Mutant.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${1:-../shared/data/mixamo}
rounds=${2:-3}
threads=${3:-2}
read -r -a bins <<< "${MESHRET_BINS:-=build/bin/meshret}"
source_npz=$data/characters/test/Mousey.npz
motion=$data/motions/Mousey/Macarena_Dance.bvh
targets=(Ortiz Castle_Guard Mutant)
methods=("model|--refine 0" "model+refine|" "copy+refine|--method copy")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
busy() { awk '/^cpu /{print $2+$3+$4+$7+$8}' /proc/stat; }        # jiffies, all CPUs
own() { awk '{print $14+$15+$16+$17}' /proc/$$/stat; }            # this shell and its waited children
hz=$(getconf CLK_TCK)
for r in $(seq "$rounds"); do
  for t in "${targets[@]}"; do
    for m in "${methods[@]}"; do
      for named in "${bins[@]}"; do
        build=${named%%=*}
        bin=${named#*=}
        label=${build:+$build: }${m%%|*}
        flags=${m#*|}
        b0=$(busy) o0=$(own) s0=$(date +%s.%N)
        # shellcheck disable=SC2086
        line=$(OMP_NUM_THREADS=$threads $bin retarget --source "$source_npz" --target "$data/characters/test/$t.npz" \
          --motion "$motion" --out "$out/x.bvh" $flags 2>&1 | grep -o '[0-9.e+]* frames/s)' | tail -1)
        b1=$(busy) o1=$(own) s1=$(date +%s.%N)
        echo "$t|$label|${line%% *}|$b0 $b1 $o0 $o1 $s0 $s1" >> "$out/runs"
      done
    done
  done
done
python3 - "$out/runs" "$rounds" "$threads" "$hz" <<'EOF'
import statistics, sys
hz = float(sys.argv[4])
def foreign(text):  # cores' worth of CPU that other processes used during the run
    b0, b1, o0, o1, s0, s1 = map(float, text.split())
    return (b1 - b0 - (o1 - o0)) / hz / (s1 - s0)
rows = [l.strip().split('|') for l in open(sys.argv[1])]
rows = [r[:3] + [foreign(r[3])] for r in rows]
print(f"retarget speed, Mousey's Macarena_Dance (494 frames), {sys.argv[3]} threads, {sys.argv[2]} interleaved rounds")
print(f"{'target':14} {'method':22} {'frames/s (median)':>18} {'range':>16} {'other CPU (cores)':>18}")
for t in dict.fromkeys(r[0] for r in rows):
    for m in dict.fromkeys(r[1] for r in rows):
        v = [float(r[2]) for r in rows if r[0] == t and r[1] == m]
        f = [float(r[3]) for r in rows if r[0] == t and r[1] == m]
        print(f"{t:14} {m:22} {statistics.median(v):18.1f} {min(v):7.1f} - {max(v):6.1f} {max(f):18.2f}")
EOF
