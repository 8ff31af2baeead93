#!/bin/bash
# ctest: the PyTorch twin (bench/meshret_torch.py) is still the C++ network, so the side-by-side
# benchmark compares the same network. For every preset the twin has the network's parameter
# count; on `tiny`, on `tiny` with the paper's extra inputs, the released code's absolute head
# and ReLU, and on `tiny` with the paper's as_released layout, the twin given the C++ weights and
# inputs (float64, masks
# with holes) gives the same outputs, loss and gradient of every parameter
# (bench_meshret --parity, meshret_torch.py --parity). Skipped (77) when Debian's python3-torch
# is not installed.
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
"$bench" --parity tiny "$work/tiny"
/usr/bin/python3 "$top/bench/meshret_torch.py" --parity "$work/tiny" --threads 1
"$bench" --parity tiny "$work/tiny_variant" --set "extra_inputs=1 head=absolute activation=relu"
/usr/bin/python3 "$top/bench/meshret_torch.py" --parity "$work/tiny_variant" --threads 1
"$bench" --parity tiny "$work/tiny_released" --set "as_released=1 extra_inputs=1"
/usr/bin/python3 "$top/bench/meshret_torch.py" --parity "$work/tiny_released" --threads 1
