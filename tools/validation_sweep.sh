#!/usr/bin/env bash
# The validation sweep of the refinement's settings (docs/QUALITY.md, "The guard, and the sweep
# that chose its settings"; the refinement itself: docs/DESIGN.md section 9): every setting runs
# on the validation split only, which holds training characters and clips:
# Mousey's six training clips retargeted onto the six other training characters (AJ,
# Big_Vegas, Goblin_D_Shareyko, Kaya, Peasant_Man, Warrok_W_Kurniawan), first FRAMES frames. No
# unseen character (Ortiz, Castle_Guard, Man, Mutant) and no unseen clip takes part, so the
# defaults chosen here can be scored on those without having been tuned on them.
#
#   tools/validation_sweep.sh [OUT_DIR] [FRAMES]       (default runs/validation, 150)
#
# Each setting is one line of SETTINGS below: a label and the eval flags it adds. Writes
# OUT_DIR/LABEL.csv and .txt per setting and prints one table: per setting, the mean over the 36
# triples of each metric over Copy's mean (contact, penetration, skate; shift is the root-relative
# MSE against Copy's result, which stands in for the MSE where there is no ground truth), and the
# worst target character's contact and penetration ratios. Runs on one thread.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/validation}
frames=${2:-150}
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
)
for setting in "${SETTINGS[@]}"; do
  label=${setting%%|*}
  flags=${setting#*|}
  [ -s "$out/$label.csv" ] && continue  # a rerun resumes the sweep
  # shellcheck disable=SC2086
  OMP_NUM_THREADS=1 build/bin/meshret eval --model none --data "$data" --split-file tools/mixamo_split.json --sources Mousey \
    --clips Angry,Gangnam_Style,Hip_Hop_Dancing,House_Dancing,Robot_Hip_Hop_Dance,Swing_Dancing \
    --targets AJ,Big_Vegas,Goblin_D_Shareyko,Kaya,Peasant_Man,Warrok_W_Kurniawan --by target --frames "$frames" \
    --refine 20 $flags --csv-out "$out/$label.csv.tmp" > "$out/$label.txt" 2>&1
  mv "$out/$label.csv.tmp" "$out/$label.csv"
done
python3 tools/sweep_table.py "$out" "${SETTINGS[@]%%|*}"
