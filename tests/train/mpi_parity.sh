#!/bin/bash
# ctest (only in a build with MPI, train/CMakeLists.txt): data-parallel training over MPI gives
# the parameters of one process with the same global batch. A few `tiny` steps, batch 4, once
# as one process and once as `mpirun -np 2` over the loopback, then tools/checkpoint_diff: the
# weights within 1e-6 of their norm (the issue's test; not bit-exact, since the two halves of the
# batch's gradient are summed in another order than one GEMM over all of it), and the distance
# each run trained within 1e-3 of itself (Adam divides gradients that are rounding noise, such as
# an attention key bias's, by their own size). Then a resume on the other number of ranks.
#   tests/train/mpi_parity.sh MESHRET CHECKPOINT_DIFF WORKDIR
set -euo pipefail
meshret=$1 diff=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
# Debian's Open MPI refuses to start as root without these; CI runs as root.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
mpi=(mpirun --oversubscribe --mca btl self,vader,tcp --mca btl_tcp_if_include lo -np 2)
"$meshret" synth --out "$work/data" --characters 3 --clips 6 --triangles 3000 --no-ground-truth > /dev/null
train=(train --data "$work/data" --preset tiny --batch 4 --checkpoint-every 0)
"$meshret" "${train[@]}" --steps 0 --out "$work/start" > /dev/null
"$meshret" "${train[@]}" --steps 6 --out "$work/one" > "$work/one.log"
"${mpi[@]}" "$meshret" "${train[@]}" --steps 6 --out "$work/two" > "$work/two.log"
grep -q "data-parallel over 2 ranks" "$work/two.log" || { echo "mpirun did not run 2 ranks:"; cat "$work/two.log"; exit 1; }
grep "allreduce" "$work/two.log"
for prefix in model. disc.; do
  "$diff" "$work/one/checkpoint.ckpt" "$work/two/checkpoint.ckpt" --prefix "$prefix" --tol 1e-6
  "$diff" "$work/one/checkpoint.ckpt" "$work/two/checkpoint.ckpt" --prefix "$prefix" --tol 1e-3 \
    --from "$work/start/checkpoint.ckpt"
done
# --resume across numbers of ranks with the same global batch: 6 steps on 2 ranks then 4 more on
# one process against 10 on one process.
cp -r "$work/two" "$work/two_then_one"
"$meshret" "${train[@]}" --steps 10 --out "$work/two_then_one" --resume > /dev/null
"$meshret" "${train[@]}" --steps 10 --out "$work/one_ten" > /dev/null
"$diff" "$work/one_ten/checkpoint.ckpt" "$work/two_then_one/checkpoint.ckpt" --prefix model. --tol 1e-6

# eval shares its triples out over the ranks: the same rows, in the same order, as one process.
targets=$(ls "$work/data/characters" | sed -n 's/\.npz$//p' | paste -sd,)
evaluate=(eval --data "$work/data" --model none --targets "$targets" --frames 20)
"$meshret" "${evaluate[@]}" --csv-out "$work/eval_one.csv" > "$work/eval_one.txt" 2> /dev/null
"${mpi[@]}" "$meshret" "${evaluate[@]}" --csv-out "$work/eval_two.csv" > "$work/eval_two.txt" 2> /dev/null
cmp "$work/eval_one.csv" "$work/eval_two.csv"
diff "$work/eval_one.txt" "$work/eval_two.txt"
echo "eval over 2 ranks: the same $(($(wc -l < "$work/eval_one.csv") - 1)) rows as one process"

# Batch retargeting shares its clips out over the ranks: the same outputs, bit for bit, and the
# same summary (its times aside, column 5) as one process, a corrupt clip reported in both, and
# a rerun under mpirun keeps every finished clip.
characters=("$work"/data/characters/*.npz)
mkdir -p "$work/clips"
cp "$work"/data/motions/"$(basename "${characters[0]}" .npz)"/*.bvh "$work/clips/"
echo "not a motion" > "$work/clips/zz_corrupt.bvh"
batch=(retarget --method copy --refine 3 --source "${characters[0]}" --motion "$work/clips"
       --target "${characters[1]},${characters[2]}")
set +e
"$meshret" "${batch[@]}" --out "$work/batch_one" > "$work/batch_one.txt" 2> /dev/null
one_code=$?
"${mpi[@]}" "$meshret" "${batch[@]}" --out "$work/batch_two" > "$work/batch_two.txt" 2> /dev/null
two_code=$?
set -e
[ $one_code -eq 1 ] && [ $two_code -eq 1 ] || { echo "a batch with a corrupt clip: exit $one_code and $two_code, not 1"; exit 1; }
grep -q "shared out over 2 ranks" "$work/batch_two.txt" || { cat "$work/batch_two.txt"; exit 1; }
for f in "$work"/batch_one/*/*.bvh; do cmp "$f" "${f/batch_one/batch_two}"; done
summary() { cut -d, -f1-4,6-9 "$1/summary.csv" | sed "s#$1#OUT#g"; }
diff <(summary "$work/batch_one") <(summary "$work/batch_two")
grep -q "failed.*zz_corrupt" "$work/batch_two/summary.csv" || { cat "$work/batch_two/summary.csv"; exit 1; }
rerun=$("${mpi[@]}" "$meshret" "${batch[@]}" --out "$work/batch_two" 2> /dev/null || true)  # exit 1: the corrupt clip
grep "^0 retargeted, [1-9][0-9]* up to date (kept), 2 failed" <<< "$rerun" || { echo "$rerun"; exit 1; }
echo "batch retargeting over 2 ranks: the same $(ls "$work"/batch_one/*/*.bvh | wc -l) outputs and summary as one process"

# Faults. Bad input stops every rank with its message (here a batch too small to share out).
if "${mpi[@]}" "$meshret" "${train[@]}" --steps 2 --batch 1 --out "$work/bad" > "$work/bad.log" 2>&1; then
  echo "a batch of 1 on 2 ranks should have failed"; exit 1
fi
grep -q "cannot be shared out over 2 ranks" "$work/bad.log" || { cat "$work/bad.log"; exit 1; }
# A rank that dies ends the job instead of leaving the other waiting in its sum.
timeout 120 "${mpi[@]}" "$meshret" "${train[@]}" --steps 1000000 --out "$work/killed" > "$work/killed.log" 2>&1 &
job=$!
for _ in $(seq 1 100); do grep -q "steps" "$work/killed.log" 2>/dev/null && break; sleep 0.2; done
pkill -9 -f -n "meshret train --data $work/data .*--out $work/killed" || true
set +e
wait $job
code=$?
set -e
[ $code -ne 0 ] && [ $code -ne 124 ] || { echo "after a rank was killed: exit $code (124: it hung)"; cat "$work/killed.log"; exit 1; }
echo "a killed rank ended the job (exit $code)"
echo "data-parallel training matches one process"
