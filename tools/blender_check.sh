#!/usr/bin/env bash
# Checks meshret's output in a real client: writes a retargeted clip as BVH and as .glb, imports
# both into Blender (headless, tools/blender_check.py) and compares the posed joints Blender shows
# with the project's own forward kinematics, and the skinned mesh Blender poses from the .glb with
# the project's own skinning (within 1e-3 of the height).
#
#   tools/blender_check.sh MESHRET JOINT_POSITIONS WORK_DIR [SOURCE TARGET MOTION]
# Without SOURCE TARGET MOTION a small synthetic dataset is made in WORK_DIR. Exits 77 (skipped)
# when blender is not installed (tools/client_check.sh). MESHRET_BLENDER names another Blender.
set -euo pipefail
meshret=$1 joint_positions=$2 work=$3
blender=${MESHRET_BLENDER:-blender}
here=$(cd "$(dirname "$0")" && pwd)
source "$here/client_check.sh"
command -v "$blender" > /dev/null || client_missing "$blender" "apt-get install blender"
for tool in "$meshret" "$joint_positions"; do
  [ -x "$tool" ] || { echo "blender check: $tool is not built (cmake --build BUILD --target meshret_cli joint_positions)"; exit 1; }
done
rm -rf "$work" && mkdir -p "$work"
if [ $# -ge 6 ]; then
  source=$4 target=$5 motion=$6
else
  "$meshret" synth --out "$work/data" --characters 2 --clips 2 --no-ground-truth > /dev/null 2>&1
  source=$work/data/characters/Synth01.npz target=$work/data/characters/Synth02.npz
  motion=$(ls "$work"/data/motions/Synth01/*.bvh | head -1)
fi
for ext in bvh glb; do
  "$meshret" retarget --method copy --refine 0 --source "$source" --target "$target" --motion "$motion" \
    --out "$work/out.$ext" | grep -v "^$"
done
frames=$("$joint_positions" "$work/out.bvh" 0 | sed 's/.*"frames": \([0-9]*\).*/\1/')
"$joint_positions" "$work/out.bvh" 0 $((frames / 2)) $((frames - 1)) > "$work/expected.json"
"$joint_positions" "$work/out.glb" --mesh "$work/out.glb" 0 $((frames / 2)) > "$work/expected_mesh.json"
"$blender" -b --factory-startup --python-exit-code 1 --python "$here/blender_check.py" -- \
  --expected "$work/expected.json" --expected-mesh "$work/expected_mesh.json" --bvh "$work/out.bvh" --glb "$work/out.glb" 2>&1 |
  grep -v -e "^$" -e "^Blender quit" -e "^Read prefs" -e "^Blender 3" -e "FutureWarning" -e "numpy.bool = bool"
