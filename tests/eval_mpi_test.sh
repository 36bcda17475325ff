#!/usr/bin/env bash
# `mpirun -np 2 dreamtown eval` on localhost: the ranks split the episodes and
# rank 0 writes the run's files, the same as one process but for wall-clock
# figures (step_hz, wall_s).
set -u
bin="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'name: tiny\ntowns: [Harbor, Metro]\nweathers: [ClearNoon]\nroute_length_m: [150, 300]\nseed: 1\nmax_seconds: 2\nvehicles: 4\nwalkers: 4\n' >"$tmp/tiny.yaml"
args=(eval --agent expert:rrtconnect,expert:bitstar --suite "$tmp/tiny.yaml" --repetitions 2)
mpirun --allow-run-as-root --oversubscribe -np 2 "$bin" "${args[@]}" --out "$tmp/mpi" --json "$tmp/mpi.json" >"$tmp/log" 2>&1 || { echo "FAIL mpirun"; cat "$tmp/log"; exit 1; }
"$bin" "${args[@]}" --out "$tmp/one" --json "$tmp/one.json" >/dev/null 2>&1 || { echo "FAIL single run"; exit 1; }
grep -q "rank 1" "$tmp/log" || { echo "FAIL: no second rank in the log"; cat "$tmp/log"; exit 1; }
# Each rank journalled its episodes; the complete run left none of them.
ls "$tmp/mpi"/episodes.partial*.jsonl >/dev/null 2>&1 && { echo "FAIL: a rank's journal is left"; ls "$tmp/mpi"; exit 1; }
# A rerun of the finished run resumes every rank from episodes.jsonl: nothing driven.
mpirun --allow-run-as-root --oversubscribe -np 2 "$bin" "${args[@]}" --out "$tmp/mpi" --json "$tmp/again.json" >"$tmp/log2" 2>&1 || { echo "FAIL mpirun rerun"; cat "$tmp/log2"; exit 1; }
[ "$(grep -c "0 to drive" "$tmp/log2")" -eq 2 ] && cmp -s "$tmp/mpi.json" "$tmp/again.json" || { echo "FAIL: the rerun drove episodes or changed the summary"; cat "$tmp/log2"; exit 1; }
python3 - "$tmp" <<'PY' || exit 1
import json, sys
t = sys.argv[1]
def strip(j):
    if isinstance(j, dict):
        return {k: strip(v) for k, v in j.items() if k not in ("step_hz", "wall_s")}
    if isinstance(j, list):
        return [strip(x) for x in j]
    return j
for a, b in [("mpi.json", "one.json"), ("mpi/summary.json", "one/summary.json")]:
    if strip(json.load(open(f"{t}/{a}"))) != strip(json.load(open(f"{t}/{b}"))):
        sys.exit(f"FAIL {a} differs from {b}")
ea = [strip(json.loads(l)) for l in open(f"{t}/mpi/episodes.jsonl")]
eb = [strip(json.loads(l)) for l in open(f"{t}/one/episodes.jsonl")]
if ea != eb or len(ea) != 8:
    sys.exit(f"FAIL episodes.jsonl differs ({len(ea)} vs {len(eb)} lines)")
PY
echo "eval_mpi: 2 ranks = 1 process, but for wall-clock figures"
