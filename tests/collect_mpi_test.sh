#!/usr/bin/env bash
# `mpirun -np 2 dreamtown collect` on localhost: the ranks split the episodes,
# rank 0 writes the manifest, and the result is byte-identical to one process.
set -u
bin="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(collect --towns Maple,Harbor --weathers ClearNoon --episodes 3 --max-ticks 25 --min-usable-s 1)
mpirun --allow-run-as-root --oversubscribe -np 2 "$bin" "${args[@]}" --out "$tmp/mpi" >"$tmp/log" 2>&1 || { echo "FAIL mpirun"; cat "$tmp/log"; exit 1; }
"$bin" "${args[@]}" --out "$tmp/one" >/dev/null 2>&1 || { echo "FAIL single run"; exit 1; }
grep -q "rank 1" "$tmp/log" || { echo "FAIL: no second rank in the log"; cat "$tmp/log"; exit 1; }
for f in "$tmp/one"/*; do
  cmp -s "$f" "$tmp/mpi/$(basename "$f")" || { echo "FAIL $(basename "$f") differs"; exit 1; }
done
echo "collect_mpi: 2 ranks = 1 process, byte for byte"
