#!/usr/bin/env bash
# Writes a retargeted clip of a small synthetic dataset as .glb and as .gltf and validates both
# with the Khronos glTF validator (tools/validate_gltf.js). Exits 77 (skipped) without node or
# the validator (tools/client_check.sh): neither is a dependency of the build or of the tests.
#
#   tools/validate_gltf.sh MESHRET WORK_DIR
set -euo pipefail
meshret=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
source "$here/client_check.sh"
command -v node > /dev/null || client_missing node "apt-get install nodejs npm"
export NODE_PATH=${NODE_PATH:-$(npm root -g 2> /dev/null || true)}
node -e 'require("gltf-validator")' 2> /dev/null || client_missing "npm's gltf-validator" "npm install -g gltf-validator"
rm -rf "$work" && mkdir -p "$work"
"$meshret" synth --out "$work/data" --characters 2 --clips 2 --no-ground-truth > /dev/null 2>&1
for ext in glb gltf; do
  "$meshret" retarget --method copy --refine 0 --source "$work/data/characters/Synth01.npz" \
    --target "$work/data/characters/Synth02.npz" --motion "$(ls "$work"/data/motions/Synth01/*.bvh | head -1)" \
    --out "$work/out.$ext" > /dev/null
done
node "$here/validate_gltf.js" "$work/out.glb" "$work/out.gltf"
