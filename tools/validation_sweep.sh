#!/usr/bin/env bash
# The validation sweep of the refinement's settings (docs/QUALITY.md, "The guard, and the sweep
# that chose its settings"; the refinement itself: docs/DESIGN.md section 9): every setting runs
# on the validation split only, which holds training characters and clips:
# Mousey's six training clips retargeted onto the six other training characters (AJ,
# Big_Vegas, Goblin_D_Shareyko, Kaya, Peasant_Man, Warrok_W_Kurniawan), first FRAMES frames. No
# unseen character (Ortiz, Castle_Guard, Man, Mutant) and no unseen clip takes part, so the
# defaults chosen here can be scored on those without having been tuned on them.
#
#   tools/validation_sweep.sh [OUT_DIR] [FRAMES] [JOBS] [LABEL ...]
#       (default runs/validation, 150 frames, 1 job, every setting)
#
# Each setting is one line of SETTINGS below: a label and the eval flags it adds. Writes
# OUT_DIR/LABEL.csv and .txt per setting and prints one table: per setting, the mean over the 36
# triples of each metric over Copy's mean (contact, penetration, skate; shift is the root-relative
# MSE against Copy's result, which stands in for the MSE where there is no ground truth), and the
# worst target character's contact and penetration ratios. Each setting runs on one thread, JOBS
# settings at a time.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/validation}
frames=${2:-150}
jobs=${3:-1}
shift $(( $# < 3 ? $# : 3 ))
data=${MESHRET_DATA:-../shared/data/mixamo}
mkdir -p "$out"
# The settings as they were measured (2026-12-19). "defaults" is the refinement before the guard
# (the guard off); since then the guard is on by default with rel25's settings, so the labels
# name what each line asks for explicitly.
SETTINGS=(
  "defaults|--refine-guard 0"
  "guard|--refine-guard 1 --guard-scales 0 --guard-relative 0"
  "guard_ladder|--refine-guard 1 --guard-scales 0.25,0 --guard-relative 0"
  "guard_tol1|--refine-guard 1 --guard-scales 0 --guard-relative 0 --guard-tolerance 1"
  "guard_ladder_tol1|--refine-guard 1 --guard-scales 0.25,0 --guard-relative 0 --guard-tolerance 1"
  "gate1|--refine-guard 0 --contact-gate 1"
  "gate1_guard_ladder|--contact-gate 1 --refine-guard 1 --guard-scales 0.25,0 --guard-relative 0"
  "guard_ladder_rel10|--refine-guard 1 --guard-scales 0.25,0 --guard-relative 0.1"
  "guard_ladder_rel25|--refine-guard 1 --guard-scales 0.25,0 --guard-relative 0.25"
  # The contact gate, measured 2026-12-22 on the defaults above (guard_ladder_rel25, gate 2)
  "gate4|--contact-gate 4"
  "gate8|--contact-gate 8"
  "gate_open|--contact-gate 1000"
  # The penetration weight (the third of --refine-weights; the others are the defaults), measured
  # 2026-12-22 on the defaults above (gate 8), whose weight was 10. The rule, fixed before this
  # sweep: no target more penetrated than under Copy, a mean shift at most 1.5 times pen10's, then
  # the lowest sum of the per-target mean contact and penetration ratios. (Since the weight is 40,
  # the gate settings above run with 40 too.)
  "pen10|--refine-weights 1,40,10,1,5,100,100,20,10"
  "pen20|--refine-weights 1,40,20,1,5,100,100,20,10"
  "pen40|--refine-weights 1,40,40,1,5,100,100,20,10"
  "pen80|--refine-weights 1,40,80,1,5,100,100,20,10"
  "pen160|--refine-weights 1,40,160,1,5,100,100,20,10"
  "pen320|--refine-weights 1,40,320,1,5,100,100,20,10"
  "pen640|--refine-weights 1,40,640,1,5,100,100,20,10"
  "pen1280|--refine-weights 1,40,1280,1,5,100,100,20,10"
  "pen2560|--refine-weights 1,40,2560,1,5,100,100,20,10"
)
run_setting() {
  local label=$1 flags=$2
  # shellcheck disable=SC2086
  OMP_NUM_THREADS=1 build/bin/meshret eval --model none --data "$data" --split-file tools/mixamo_split.json --sources Mousey \
    --clips Angry,Gangnam_Style,Hip_Hop_Dancing,House_Dancing,Robot_Hip_Hop_Dance,Swing_Dancing \
    --targets AJ,Big_Vegas,Goblin_D_Shareyko,Kaya,Peasant_Man,Warrok_W_Kurniawan --by target --frames "$frames" \
    --refine 20 $flags --csv-out "$out/$label.csv.tmp" > "$out/$label.txt" 2>&1
  mv "$out/$label.csv.tmp" "$out/$label.csv"
}
if [ $# -gt 0 ]; then  # only the named settings
  wanted=" $* "
  chosen=()
  for setting in "${SETTINGS[@]}"; do
    [[ $wanted == *" ${setting%%|*} "* ]] && chosen+=("$setting")
  done
  [ ${#chosen[@]} -eq $# ] || { echo "validation_sweep.sh: unknown setting among: $*" >&2; exit 2; }
  SETTINGS=("${chosen[@]}")
fi
running=0
for setting in "${SETTINGS[@]}"; do
  label=${setting%%|*}
  [ -s "$out/$label.csv" ] && continue  # a rerun resumes the sweep
  if [ "$running" -ge "$jobs" ]; then wait -n; running=$((running - 1)); fi
  run_setting "$label" "${setting#*|}" &
  running=$((running + 1))
done
# Each remaining one in turn, so that a setting that fails stops the sweep (set -e) instead of
# leaving a hole in the table.
while [ "$running" -gt 0 ]; do wait -n; running=$((running - 1)); done
python3 tools/sweep_table.py "$out" "${SETTINGS[@]%%|*}"
