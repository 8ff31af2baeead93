# Sourced by the real-client checks (tools/blender_check.sh, tests/blender/addon_check.sh,
# tools/validate_gltf.sh): what to do when the client a check needs is not installed.
#
# Blender and the glTF validator are never dependencies of the build or of the README's
# commands, so a check without its client is skipped (exit 77, which ctest shows as skipped).
# CI installs both (tools/setup_clients) and sets MESHRET_REQUIRE_CLIENTS=1, so that there a
# missing client fails the check instead of hiding behind a skip.
client_missing() {
  local what=$1 how=$2
  if [ "${MESHRET_REQUIRE_CLIENTS:-0}" = 1 ]; then
    echo "failed: $what is not installed, and MESHRET_REQUIRE_CLIENTS=1 says it must be ($how)"
    exit 1
  fi
  echo "skipped: $what is not installed ($how to run this check)"
  exit 77
}
