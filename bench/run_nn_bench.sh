#!/bin/bash
# Runs the nn benchmark (bench_nn) and its PyTorch twin (bench_nn_torch.py) on the same shapes,
# one after the other, and prints one table: project ms, PyTorch ms and project / PyTorch
# (below 1: the project is faster), and "new buffers": how many buffers one project call took from
# the system instead of autograd's pool (each costs page faults). Benchmarks assert nothing.
#
#   bench/run_nn_bench.sh [--build DIR] [--repeats N] [--pointnet-batch B] [--only M] [--threads N]
#                         [--tcmalloc]
#
#   --build DIR         the build folder holding bench/bench_nn (default: build)
#   --repeats N         timed runs per row, the median is reported (default 5)
#   --pointnet-batch B  the PointNet input is [B, 30, 48, 60, 23]; the paper's B = 16 needs about
#                       33 GB for forward+backward (project) and 17 GB (PyTorch), so pass a
#                       smaller B on smaller machines (GFLOP/s do not depend on B at these sizes)
#   --only M            pointnet, encoder or decoder
#   --threads N         threads for both (default 2: OMP_NUM_THREADS for the project,
#                       torch.set_num_threads for PyTorch)
#   --tcmalloc          run both under libtcmalloc_minimal (LD_PRELOAD) instead of glibc's malloc
#
# PyTorch runs in Debian's /usr/bin/python3 (python3-torch).
set -euo pipefail

top=$(cd "$(dirname "$0")/.." && pwd)
build="$top/build"
common=()
threads=2
preload=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --repeats|--pointnet-batch|--only) common+=("$1" "$2"); shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --tcmalloc)
      preload=$(ls /usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 2>/dev/null || true)
      [ -n "$preload" ] || { echo "run_nn_bench: libtcmalloc_minimal.so.4 not found (apt-get install libtcmalloc-minimal4)" >&2; exit 2; }
      shift ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run_nn_bench: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
bench="$build/bench/bench_nn"
[ -x "$bench" ] || { echo "run_nn_bench: $bench not found; build it: cmake --build $build --target bench_nn" >&2; exit 2; }

project_out=$(mktemp) torch_out=$(mktemp)
trap 'rm -f "$project_out" "$torch_out"' EXIT

echo "load before: $(uptime | sed 's/.*load average/load average/')"
echo "allocator: ${preload:-glibc malloc}; threads: $threads"
LD_PRELOAD="$preload" OMP_NUM_THREADS="$threads" "$bench" --tsv "${common[@]}" > "$project_out"
LD_PRELOAD="$preload" /usr/bin/python3 "$top/bench/bench_nn_torch.py" --tsv --threads "$threads" "${common[@]}" > "$torch_out"
echo "load after:  $(uptime | sed 's/.*load average/load average/')"
grep '^#' "$project_out" | sed 's/^# /project: /'
grep '^#' "$torch_out" | sed 's/^# /pytorch: /'
echo

# Rows are "model <TAB> pass <TAB> ms <TAB> GFLOP/s" in both outputs; join them on model and pass.
awk -F'\t' '
  FNR == NR { if ($0 !~ /^#/) { torch_ms[$1 FS $2] = $3; torch_gf[$1 FS $2] = $4 } next }
  /^#/ { next }
  !header++ {
    printf "%-36s %-20s %11s %9s %11s %9s %9s %12s\n", "model", "pass", "project ms", "GFLOP/s", "PyTorch ms", "GFLOP/s", "ratio", "new buffers"
  }
  {
    key = $1 FS $2
    if (key in torch_ms)
      printf "%-36s %-20s %11.1f %9.1f %11.1f %9.1f %9.2f %12s\n", $1, $2, $3, $4, torch_ms[key], torch_gf[key], $3 / torch_ms[key], $5
    else
      printf "%-36s %-20s %11.1f %9.1f %11s %9s %9s %12s\n", $1, $2, $3, $4, "-", "-", "-", $5
  }
' "$torch_out" "$project_out"
