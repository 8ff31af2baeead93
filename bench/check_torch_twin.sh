#!/bin/bash
# ctest: the PyTorch twin (bench/meshret_torch.py) still has the C++ network's parameter count
# for every preset, so the side-by-side benchmark compares the same network. Skipped (77) when
# Debian's python3-torch is not installed.
#   bench/check_torch_twin.sh BENCH_MESHRET
set -euo pipefail
bench="$1"
top=$(cd "$(dirname "$0")/.." && pwd)
/usr/bin/python3 -c "import torch" 2>/dev/null || { echo "python3-torch not installed: skipped"; exit 77; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for preset in tiny small paper; do
  "$bench" --shapes "$preset" > "$work/$preset.json"
  /usr/bin/python3 "$top/bench/meshret_torch.py" --shapes "$work/$preset.json" --check-parameters --threads 1
done
