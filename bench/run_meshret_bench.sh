#!/bin/bash
# The whole MeshRet network against its PyTorch twin (bench/meshret_torch.py), preset by preset,
# on the same shapes and the same thread count, each pass in its own process so that peak memory
# is the pass's own; prints one table: forward (inference) time and frames/s, training step time
# (forward + backward), peak resident memory, and the speed ratio PyTorch time / meshret time
# (above 1: meshret is faster). Benchmarks assert nothing.
#
#   bench/run_meshret_bench.sh [--build DIR] [--presets tiny,small,paper] [--batch B]
#                              [--repeats N] [--threads N]
#
#   --build DIR       the build folder holding bench/bench_meshret (default: build)
#   --presets LIST    default small,paper
#   --batch B         windows of 30 frames per call (default 1)
#   --repeats N       timed runs per pass after one warm-up, the median is reported (default 3)
#   --threads N       threads for both (default 2: OMP_NUM_THREADS for meshret,
#                     torch.set_num_threads for PyTorch)
#
# PyTorch runs in Debian's /usr/bin/python3 (apt-get install python3-torch libopenblas0-openmp);
# without it only meshret's columns are filled and the script says so. OpenBLAS's OpenMP build
# is the BLAS PyTorch uses then; its kernel is printed (OPENBLAS_VERBOSE=2). OpenBLAS picks its
# Haswell (AVX2) kernels on this AMD EPYC although the CPU has AVX-512; for a fair comparison
# the script asks for the SkylakeX (AVX-512) kernels where /proc/cpuinfo shows avx512f
# (OPENBLAS_CORETYPE; set it yourself to override).
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
build="$top/build"
presets="small,paper"
batch=1
repeats=3
threads=2
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --presets) presets="$2"; shift 2 ;;
    --batch) batch="$2"; shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run_meshret_bench: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
bench="$build/bench/bench_meshret"
[ -x "$bench" ] || { echo "run_meshret_bench: $bench not built (cmake --build $build)" >&2; exit 2; }

have_torch=1
/usr/bin/python3 -c "import torch" 2>/dev/null || {
  have_torch=0
  echo "# PyTorch not installed: sudo apt-get install python3-torch libopenblas0-openmp; meshret only"
}
if [ -z "${OPENBLAS_CORETYPE:-}" ] && grep -q -m1 avx512f /proc/cpuinfo; then export OPENBLAS_CORETYPE=SkylakeX; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
value() { awk -v k="$2" '$2 == k { print $3 }' "$1"; }

echo "# $(nproc) cores, $threads threads, batch $batch x 30 frames, medians of $repeats runs; $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
printf "%-7s %-12s %10s %10s %10s %9s %12s %12s %9s %10s %10s\n" preset pass meshret_ms torch_ms "torch/mr" \
  "" "mr_frames/s" "tc_frames/s" "" mr_peak_MB tc_peak_MB
IFS=, read -ra list <<< "$presets"
for p in "${list[@]}"; do
  "$bench" --shapes "$p" > "$work/$p.json"
  OMP_NUM_THREADS=$threads "$bench" --network "$p" --batch "$batch" --repeats "$repeats" > "$work/$p.mr"
  if [ $have_torch = 1 ]; then
    OMP_NUM_THREADS=$threads OPENBLAS_VERBOSE=2 /usr/bin/python3 "$top/bench/meshret_torch.py" --shapes "$work/$p.json" \
      --batch "$batch" --repeats "$repeats" --threads "$threads" > "$work/$p.tc" 2> "$work/$p.tc.err" || true
    grep -m1 "^# torch" "$work/$p.tc" || true
    grep -m1 -i "core" "$work/$p.tc.err" | sed 's/^/# OpenBLAS: /' || true
  else
    : > "$work/$p.tc"
  fi
  for pass in forward train_step; do
    mr=$(value "$work/$p.mr" ${pass}_ms); tc=$(value "$work/$p.tc" ${pass}_ms)
    awk -v p="$p" -v pass="$pass" -v mr="$mr" -v tc="$tc" -v B="$batch" \
        -v mrm="$(value "$work/$p.mr" peak_rss_mb)" -v tcm="$(value "$work/$p.tc" peak_rss_mb)" 'BEGIN {
      fps = (pass == "forward") ? sprintf("%12.1f", B * 30 / (mr / 1000)) : sprintf("%12s", "")
      tfps = (pass == "forward" && tc != "") ? sprintf("%12.1f", B * 30 / (tc / 1000)) : sprintf("%12s", "")
      printf "%-7s %-12s %10.1f %10s %10s %9s %s %s %9s %10s %10s\n", p, pass, mr, (tc == "" ? "-" : tc),
        (tc == "" ? "-" : sprintf("%.2fx", tc / mr)), "", fps, tfps, "", (pass == "train_step" ? mrm : ""),
        (pass == "train_step" ? (tcm == "" ? "-" : tcm) : "")
    }'
  done
done
echo "# peak memory is each process's maximum resident set after both passes; ratios above 1: meshret faster"
