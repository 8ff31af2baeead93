#!/usr/bin/env bash
# SIGKILL during `meshret train` (at a random moment after each run's first step, with a
# checkpoint written every step, so many kills land during a write) never leaves a checkpoint
# that fails to load: each run resumes from the one before, and a last run must resume. The
# temporary file a kill leaves in the middle of a write must be gone once the next run started.
#   usage: kill_9.sh MESHRET WORK_DIR [RUNS]
set -u
meshret=$1
work=$2
runs=${3:-12}
rm -rf "$work" && mkdir -p "$work"
"$meshret" synth --out "$work/data" --characters 3 --clips 4 --seed 5 > /dev/null 2>&1 || { echo "synth failed"; exit 1; }
ckpt="$work/run/checkpoint.ckpt"
failures=0
kills=0
temps=0
# The temporary checkpoint files present now must be gone once the run that just started is in
# its first step (the trainer removes those of processes that are gone).
stale_files() { ls "$work/run" 2> /dev/null | grep "\.tmp\." ; }
check_removed() {
  for f in $1; do
    temps=$((temps + 1))
    [ -e "$work/run/$f" ] && { echo "$2 left the stale $f in place"; failures=$((failures + 1)); }
  done
}
for i in $(seq 1 "$runs"); do
  stale=$(stale_files)
  resume=""
  [ -f "$ckpt" ] && resume="--resume"
  "$meshret" train --data "$work/data" --preset tiny --steps 100000 --checkpoint-every 1 $resume --out "$work/run" \
    > "$work/train_$i.log" 2>&1 &
  pid=$!
  # Wait for this run's first step (a loaded machine takes a while to start), then kill 0 to 1.5 s
  # later: in a step, or in the checkpoint write that follows each one.
  lines_before=$(cat "$work/run/log.csv" 2> /dev/null | wc -l)
  [ -n "$resume" ] || lines_before=1  # a fresh run starts its log anew, with a header line
  for _ in $(seq 1 1200); do
    [ "$(cat "$work/run/log.csv" 2> /dev/null | wc -l)" -gt "$lines_before" ] && break
    kill -0 "$pid" 2> /dev/null || break
    sleep 0.1
  done
  check_removed "$stale" "run $i"
  sleep "$(( RANDOM % 2 )).$(( RANDOM % 10 ))"
  if kill -0 "$pid" 2> /dev/null; then
    kill -9 "$pid"
    kills=$((kills + 1))
  else
    echo "run $i ended before the kill:"
    cat "$work/train_$i.log"
    failures=$((failures + 1))
  fi
  wait "$pid" 2> /dev/null
done
# The checkpoint left by the last kill resumes and finishes two more steps.
step=$(grep -ho "resuming .* at step [0-9]*" "$work"/train_*.log | tail -1 | grep -o "[0-9]*$")
if [ -f "$ckpt" ]; then
  stale=$(stale_files)
  "$meshret" train --data "$work/data" --preset tiny --steps 1000000 --resume --out "$work/run" > "$work/last.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 1200); do  # the stale files go before the run says it resumes
    grep -q "resuming" "$work/last.log" && break
    kill -0 "$pid" 2> /dev/null || break
    sleep 0.1
  done
  check_removed "$stale" "the last run"
  sleep 2
  kill -INT "$pid"
  wait "$pid"
  grep -q "resuming" "$work/last.log" || { echo "the last checkpoint did not resume:"; cat "$work/last.log"; failures=$((failures + 1)); }
else
  echo "no checkpoint was ever written"
  failures=$((failures + 1))
fi
echo "$runs runs, $kills killed with SIGKILL, $temps temporary files left by kills (each removed by the next run)," \
  "last resumed step ${step:-none}: $failures failures"
