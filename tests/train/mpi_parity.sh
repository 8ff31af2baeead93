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
