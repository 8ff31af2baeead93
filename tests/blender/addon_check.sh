#!/usr/bin/env bash
# ctest: the Blender add-on (blender/meshret_retarget.py) run headless in Debian's Blender on two
# synthetic characters; tests/blender/test_addon.py says what it checks. Exits 77 (skipped) when
# blender is not installed (tools/client_check.sh).
#   tests/blender/addon_check.sh MESHRET JOINT_POSITIONS WORK_DIR
set -euo pipefail
meshret=$1 joint_positions=$2 work=$3
blender=${MESHRET_BLENDER:-blender}
top=$(cd "$(dirname "$0")/../.." && pwd)
source "$top/tools/client_check.sh"
command -v "$blender" > /dev/null || client_missing "$blender" "apt-get install blender"
rm -rf "$work" && mkdir -p "$work/run"
"$meshret" synth --out "$work/data" --characters 2 --clips 2 --triangles 3000 --no-ground-truth > /dev/null 2>&1
chars=$work/data/characters
clip=$(ls "$work"/data/motions/Synth01/*.bvh | head -1)
# The scene's two characters: Synth01 playing its clip, and Synth02 (written with a clip, which the
# test removes).
"$meshret" retarget --method copy --refine 0 --source "$chars/Synth01.npz" --target "$chars/Synth01.npz" \
  --motion "$clip" --out "$work/source.glb" > /dev/null
"$meshret" retarget --method copy --refine 0 --source "$chars/Synth01.npz" --target "$chars/Synth02.npz" \
  --motion "$clip" --out "$work/target.glb" > /dev/null
"$blender" -b --factory-startup --python-exit-code 1 --python "$top/tests/blender/test_addon.py" -- \
  --addon "$top/blender/meshret_retarget.py" --meshret "$meshret" --joint-positions "$joint_positions" \
  --source "$work/source.glb" --target "$work/target.glb" --work "$work/run" 2>&1 |
  grep -v -e "^$" -e "^Blender quit" -e "^Read prefs" -e "^Blender 3" -e "FutureWarning" -e "numpy.bool = bool"
