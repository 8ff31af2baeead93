#!/usr/bin/env bash
# Ctrl-C during `meshret train` saves a checkpoint and exits cleanly (code 130), and --resume
# continues from it.  usage: ctrl_c.sh MESHRET WORK_DIR
set -u
meshret=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$meshret" synth --out "$work/data" --characters 3 --clips 4 --seed 5 > /dev/null 2>&1 || { echo "synth failed"; exit 1; }
"$meshret" train --data "$work/data" --preset tiny --steps 100000 --checkpoint-every 0 --out "$work/run" \
  > "$work/train.log" 2>&1 &
pid=$!
# Wait until training has started (the CSV log has a step), then interrupt.
for _ in $(seq 1 300); do
  [ -f "$work/run/log.csv" ] && [ "$(wc -l < "$work/run/log.csv")" -ge 3 ] && break
  sleep 0.1
done
kill -INT "$pid"
wait "$pid"
code=$?
[ "$code" -eq 130 ] || { echo "exit code $code, expected 130"; cat "$work/train.log"; exit 1; }
[ -s "$work/run/checkpoint.ckpt" ] || { echo "no checkpoint after Ctrl-C"; exit 1; }
grep -q "interrupted at step" "$work/train.log" || { echo "no 'interrupted' message"; cat "$work/train.log"; exit 1; }
steps=$(grep -o "interrupted at step [0-9]*" "$work/train.log" | grep -o "[0-9]*$")
"$meshret" train --data "$work/data" --preset tiny --steps $((steps + 2)) --resume --out "$work/run" \
  > "$work/resume.log" 2>&1 || { echo "resume failed"; cat "$work/resume.log"; exit 1; }
grep -q "resuming .* at step $steps" "$work/resume.log" || { echo "did not resume at step $steps"; cat "$work/resume.log"; exit 1; }
echo "Ctrl-C at step $steps saved a checkpoint; resume continued from it"
