#!/bin/bash
# The whole MeshRet network against its PyTorch twin (bench/meshret_torch.py), preset by preset,
# on the same shapes and the same thread count, each pass in its own process so that peak memory
# is the pass's own; prints one table: forward (inference) time and frames/s, the forward +
# backward step, peak resident memory, and the speed ratio PyTorch time / meshret time (above 1:
# meshret is faster). Benchmarks assert nothing.
#
#   bench/run_meshret_bench.sh [--build DIR] [--presets tiny,small,paper] [--batch B]
#                              [--repeats N] [--rounds R] [--threads N]
#
#   --build DIR       the build folder holding bench/bench_meshret (default: build)
#   --presets LIST    default small,paper
#   --batch B         windows of 30 frames per call (default 1)
#   --repeats N       timed runs per pass after one warm-up; each process reports its median (default 3)
#   --rounds R        interleaved rounds: every round runs every preset on both sides in turn, so
#                     that a drift of the machine reaches both alike (default 3); the table shows
#                     the median of the rounds and their range
#   --threads N       threads for both (default 2: OMP_NUM_THREADS for meshret,
#                     torch.set_num_threads for PyTorch)
#
# PyTorch is run as a competent user runs it, not handicapped: Debian's /usr/bin/python3 with
# python3-torch and libopenblas0-openmp, tcmalloc preloaded (libtcmalloc-minimal4) when it is
# installed, and in whichever setting is fastest for it: every round runs PyTorch on the kernels
# this environment presets (OPENBLAS_CORETYPE=Haswell, AVX2) and on OpenBLAS's own choice
# (OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset for that process alone, env -u), each on the
# given threads and on one; the table takes, pass by pass, the setting with the lowest median and
# names it ("setting"). The kernel OpenBLAS used is printed (OPENBLAS_VERBOSE=2). Without PyTorch only
# meshret's columns are filled and the script says so.
#
# Foreign load: for every run, the CPU time that other processes used meanwhile (from /proc/stat,
# minus the run's own), in cores; a run beside more than 0.2 cores of other work is marked "*".
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
build="$top/build"
presets="small,paper"
batch=1
repeats=3
rounds=3
threads=2
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --presets) presets="$2"; shift 2 ;;
    --batch) batch="$2"; shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --rounds) rounds="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; exit 0 ;;
    *) echo "run_meshret_bench: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
bench="$build/bench/bench_meshret"
[ -x "$bench" ] || { echo "run_meshret_bench: $bench not built (cmake --build $build)" >&2; exit 2; }

have_torch=1
/usr/bin/python3 -c "import torch" 2>/dev/null || {
  have_torch=0
  echo "# PyTorch not installed: sudo apt-get install python3-torch libopenblas0-openmp libtcmalloc-minimal4; meshret only"
}
tcmalloc=$(ls /usr/lib/*/libtcmalloc_minimal.so.4 2>/dev/null | head -1 || true)
# The settings PyTorch is tried with: "preset" keeps the environment's OpenBLAS variables, "own"
# unsets them so that OpenBLAS detects the CPU itself; each on the given threads and, where that
# is more than one, on one thread too ("-1t"): on this 2-core machine PyTorch has run its
# two-thread passes at half its one-thread speed in some sessions (docs/RESULTS.md), and a user
# who sets the threads would take the faster.
torch_env=(env OPENBLAS_VERBOSE=2)
[ -n "$tcmalloc" ] && torch_env+=(LD_PRELOAD="$tcmalloc")
settings=(preset own)
[ "$threads" -gt 1 ] && settings+=(preset-1t own-1t)
kernel_env() { case "$1" in own*) echo "-u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE" ;; esac; true; }
setting_threads() { case "$1" in *-1t) echo 1 ;; *) echo "$threads" ;; esac; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
value() { awk -v k="$2" '$2 == k { print $3 }' "$1"; }
busy_jiffies() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 }' /proc/stat; }
children_jiffies() { awk '{ print $16 + $17 }' "/proc/$$/stat"; }

# run NAME COMMAND...: stdout to $work/NAME, stderr to NAME.err; the foreign load to NAME.load.
run() {
  local name=$1; shift
  local hz b0 c0 t0 b1 c1 t1
  hz=$(getconf CLK_TCK)
  b0=$(busy_jiffies); c0=$(children_jiffies); t0=$(date +%s.%N)
  "$@" > "$work/$name" 2> "$work/$name.err" || true
  b1=$(busy_jiffies); c1=$(children_jiffies); t1=$(date +%s.%N)
  awk -v b="$((b1 - b0))" -v c="$((c1 - c0))" -v t="$t0" -v u="$t1" -v hz="$hz" \
    'BEGIN { f = (b - c) / hz / (u - t); if (f < 0) f = 0; printf "%.2f\n", f }' > "$work/$name.load"
}

echo "# $(nproc) cores, $threads threads, batch $batch x 30 frames, $rounds interleaved rounds, medians of $repeats runs each; $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "# PyTorch: $([ $have_torch = 1 ] && echo "tcmalloc ${tcmalloc:-not installed (glibc malloc)}; settings ${settings[*]}: OpenBLAS kernels preset (OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-unset}) or own (unset), on $threads threads or (-1t) one; the fastest per pass" || echo none)"
IFS=, read -ra list <<< "$presets"
for p in "${list[@]}"; do "$bench" --shapes "$p" > "$work/$p.json"; done
for r in $(seq 1 "$rounds"); do
  for p in "${list[@]}"; do
    run "$p.$r.mr" env OMP_NUM_THREADS="$threads" "$bench" --network "$p" --batch "$batch" --repeats "$repeats"
    for k in "${settings[@]}"; do
      if [ $have_torch = 1 ]; then
        t=$(setting_threads "$k")
        # shellcheck disable=SC2046  # kernel_env's words are env's options, which precede its assignments
        run "$p.$r.$k" env $(kernel_env "$k") "${torch_env[@]:1}" OMP_NUM_THREADS="$t" /usr/bin/python3 \
          "$top/bench/meshret_torch.py" --shapes "$work/$p.json" --batch "$batch" --repeats "$repeats" --threads "$t"
        [ "$r" = 1 ] && { grep -m1 "^# torch" "$work/$p.$r.$k" | sed "s/^# /# $k kernels: /" || true
                          grep -m1 -i "core" "$work/$p.$r.$k.err" | sed "s/^/# $k kernels: OpenBLAS /" || true; }
      else
        : > "$work/$p.$r.$k"; echo 0 > "$work/$p.$r.$k.load"
      fi
    done
  done
done
printf "%-7s %-11s %-22s %-22s %-10s %-18s %-12s %-14s %s\n" preset pass "meshret ms (range)" "torch ms (range)" \
  setting "torch/mr (range)" "mr frames/s" "peak MB mr/tc" "other load, cores (max)"
for p in "${list[@]}"; do
  for pass in forward train_step; do
    mr=""; tc=""; mem=""; load=0
    for r in $(seq 1 "$rounds"); do
      mr+="$(value "$work/$p.$r.mr" ${pass}_ms) "
      load=$(cat "$work/$p.$r.mr.load" | awk -v m="$load" '{ if ($1 > m) m = $1 } END { print m }')
    done
    # Per setting "name=v1 v2 ..;", its rounds' times, and "name=MB;" its first round's memory.
    for k in "${settings[@]}"; do
      tc+="$k="; for r in $(seq 1 "$rounds"); do tc+="$(value "$work/$p.$r.$k" ${pass}_ms) "; done; tc+=";"
      mem+="$k=$(value "$work/$p.1.$k" peak_rss_mb);"
      for r in $(seq 1 "$rounds"); do
        load=$(cat "$work/$p.$r.$k.load" | awk -v m="$load" '{ if ($1 > m) m = $1 } END { print m }')
      done
    done
    awk -v p="$p" -v pass="$pass" -v mr="$mr" -v tc="$tc" -v mem="$mem" -v B="$batch" -v load="$load" \
        -v mrm="$(value "$work/$p.1.mr" peak_rss_mb)" '
    function median(a, n,   i, j, t) { for (i = 1; i <= n; ++i) for (j = i + 1; j <= n; ++j) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
                                       return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }
    BEGIN {
      n = split(mr, m, " "); mm = median(m, n); lo = m[1]; hi = m[n]
      cell_mr = sprintf("%.1f (%.1f-%.1f)", mm, lo, hi)
      cell_tc = "-"; cell_ratio = "-"; best = "-"; tcm = ""
      ns = split(mem, memory, ";")
      for (i = 1; i <= ns; ++i) { split(memory[i], kv, "="); peak[kv[1]] = kv[2] }
      # The fastest setting by median; its rounds give the range.
      ns = split(tc, settings, ";")
      for (i = 1; i <= ns; ++i) {
        split(settings[i], kv, "="); k = split(kv[2], t, " ")
        if (k != n || n == 0) continue
        tm = median(t, k)
        if (best == "-" || tm < bm) { best = kv[1]; bm = tm; bl = t[1]; bh = t[k]; tcm = peak[kv[1]] }
      }
      if (best != "-") { cell_tc = sprintf("%.1f (%.1f-%.1f)", bm, bl, bh)
                         cell_ratio = sprintf("%.2fx (%.2f-%.2f)", bm / mm, bl / hi, bh / lo) }
      fps = (pass == "forward") ? sprintf("%.0f", B * 30 / (mm / 1000)) : ""
      memcell = (pass != "forward") ? mrm "/" (tcm == "" ? "-" : tcm) : ""
      printf "%-7s %-11s %-22s %-22s %-10s %-18s %-12s %-14s %s%s\n", p, pass, cell_mr, cell_tc, best, cell_ratio, fps, memcell, load, (load > 0.2 ? " *" : "")
    }'
  done
done
echo "# train_step: forward + mean(out^2) + backward. PyTorch keeps every activation; meshret keeps all but the DMI per-sensor nets' (meshret/model.cpp), whose backward computes them again, and that time is in its figure"
echo "# ranges are min-max over the rounds (the ratio's: worst to best pairing); setting: PyTorch's fastest (preset: the environment's OpenBLAS kernels, own: OpenBLAS's choice; -1t: on one thread); * : more than 0.2 cores of other work during a run, repeat it on an idle machine"
