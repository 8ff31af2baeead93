#!/usr/bin/env bash
# The picture of the Blender add-on's panel in the README (docs/blender_panel.png): Blender with
# its window under a virtual X server (Debian's xvfb), the add-on loaded, two synthetic characters.
#   tools/blender_panel_picture.sh MESHRET OUT.png
set -euo pipefail
meshret=$1 out=$2
for tool in blender xvfb-run; do
  command -v $tool > /dev/null || { echo "needs $tool (apt-get install blender xvfb xauth)"; exit 1; }
done
top=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$meshret" synth --out "$work/data" --characters 2 --clips 2 --triangles 3000 --no-ground-truth > /dev/null 2>&1
chars=$work/data/characters clip=$(ls "$work"/data/motions/Synth01/*.bvh | head -1)
"$meshret" retarget --method copy --refine 0 --source "$chars/Synth01.npz" --target "$chars/Synth01.npz" \
  --motion "$clip" --out "$work/source.glb" > /dev/null
"$meshret" retarget --method copy --refine 0 --source "$chars/Synth01.npz" --target "$chars/Synth02.npz" \
  --motion "$clip" --out "$work/target.glb" > /dev/null
# An empty scene file: opening one skips the splash screen.
blender -b --factory-startup --python-expr \
  "import bpy; bpy.ops.wm.read_factory_settings(use_empty=True); bpy.ops.wm.save_as_mainfile(filepath='$work/empty.blend')" \
  > /dev/null 2>&1
timeout 300 xvfb-run -a -s "-screen 0 1400x800x24" blender "$work/empty.blend" --python "$top/tools/blender_panel_picture.py" \
  -- "$top/blender/meshret_retarget.py" "$work/source.glb" "$work/target.glb" "$(realpath -m "$out")" > "$work/log" 2>&1 ||
  { cat "$work/log"; exit 1; }
echo "wrote $out"
