#!/usr/bin/env bash
# `dreamtown train` on a micro dataset with a micro model: the run directory's
# files, metrics per logged step, a checkpoint that --resume continues from
# (the same numbers as one uninterrupted run), and bad input.
set -u
bin="$1"
source "$(dirname "$0")/micro_model.sh"
"$bin" collect --towns Maple --weathers ClearNoon --episodes 2 --max-ticks 30 --min-usable-s 1 --out "$tmp/data" >/dev/null 2>&1 || { echo "FAIL collect"; exit 1; }
micro+=(--log-every 1 --checkpoint-every 2 --picture-every 3)
"$bin" train --data "$tmp/data" --out "$tmp/one" --steps 6 "${micro[@]}" >"$tmp/log" 2>&1 && ok "train" || { bad "train"; tail -5 "$tmp/log"; }
for f in config.yaml metrics.jsonl checkpoints/last.pt curves.png pictures/bev_3.png pictures/last.png; do
  [ -s "$tmp/one/$f" ] && ok "run has $f" || bad "run has $f"
done
/usr/bin/python3 - "$tmp/one/metrics.jsonl" <<'PY' && ok "metrics lines" || bad "metrics lines"
import json, math, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert [l["step"] for l in lines] == [1, 2, 3, 4, 5, 6], [l["step"] for l in lines]
for l in lines:
    assert math.isfinite(l["loss"]) and l["samples_per_s"] > 0 and l["lr"] > 0
    assert {"action", "bev_segmentation", "bev_centre", "bev_offset", "kl"} <= set(l["terms"]), l["terms"]
PY
# --minutes: the schedule is planned from steps 1-3, then again from steps 4-20
# (steps 1-3 include the loader's warm-up; the first plan reaches step 20 at
# least), then every 100 steps from the speed since (logged when the end has
# moved by 1 % or more since last logged); the run ends on the plan or the
# clock. 30 s: under a loaded ctest a micro step can take 0.9 s; on a machine
# loaded far beyond that (3-7 s a step seen beside two trainings and an
# evaluation) the clock ends the run before step 20, and then the one plan and
# the clock are checked instead.
"$bin" train --data "$tmp/data" --out "$tmp/timed" --minutes 0.5 "${micro[@]}" >"$tmp/log" 2>&1 &&
  /usr/bin/python3 - "$tmp/log" "$tmp/timed/metrics.jsonl" <<'PY' && ok "--minutes plans at steps 3 and 20, then every 100" || { bad "--minutes plans at steps 3 and 20, then every 100"; tail -5 "$tmp/log"; }
import json, re, sys
log = open(sys.argv[1]).read()
plans = [int(m.group(1)) for m in re.finditer(r"s a step: (\d+) steps fit", log)]
steps = [json.loads(l)["step"] for l in open(sys.argv[2])]
done = re.search(r"trained (\d+) of (\d+) steps in ([\d.]+) s", log)
assert plans and plans[0] >= 20 and done and int(done.group(1)) == steps[-1], (plans, done)
total = int(done.group(2))  # the last plan, logged or not
if steps[-1] >= 20:  # reached the re-plans, and ended on the last or on the clock
    assert len(plans) >= 2 and min(plans[1:]) >= 20 and steps[-1] <= total, (steps[-1], plans, total)
    assert abs(total - plans[-1]) * 100 < plans[-1], (plans, total)  # unlogged plans move it < 1 %
else:  # a machine so loaded that the clock ran out before step 20
    assert len(plans) == 1 and float(done.group(3)) >= 29, (steps[-1], plans, done.group(0))
PY
# The run records the look of its images: its dataset's renderer version.
/usr/bin/python3 - "$tmp/data/manifest.json" "$tmp/one/dataset.json" <<'PY' && ok "run records its data's renderer version" || bad "run records its data's renderer version"
import json, sys
m, d = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert d["renderer_versions"] == [m["settings"]["renderer_version"]], (d, m["settings"])
PY
# Stopped after 4 steps (as if killed after the checkpoint at 4), then resumed to 6: same numbers.
"$bin" train --data "$tmp/data" --out "$tmp/two" --steps 6 "${micro[@]}" --minutes 1000 >/dev/null 2>&1
rc=$?
[ $rc -eq 2 ] && ok "--steps with --minutes refused" || bad "--steps with --minutes refused (rc $rc)"
"$bin" train --data "$tmp/data" --out "$tmp/two" --steps 6 --stop-after 4 "${micro[@]}" >/dev/null 2>&1
"$bin" train --data "$tmp/data" --out "$tmp/two" "${micro[@]}" --resume >"$tmp/log" 2>&1 && grep -q "resuming .* at step 4 of 6" "$tmp/log" && ok "resume" || { bad "resume"; tail -3 "$tmp/log"; }
/usr/bin/python3 - "$tmp/one/metrics.jsonl" "$tmp/two/metrics.jsonl" <<'PY' && ok "resumed run = uninterrupted run" || bad "resumed run = uninterrupted run"
import json, sys
a = [json.loads(l) for l in open(sys.argv[1])]
b = [json.loads(l) for l in open(sys.argv[2])]
assert [l["step"] for l in b] == [1, 2, 3, 4, 5, 6], [l["step"] for l in b]
for x, y in zip(a, b):
    assert abs(x["loss"] - y["loss"]) <= 1e-4 * max(1, abs(x["loss"])), (x["step"], x["loss"], y["loss"])
    assert x["lr"] == y["lr"]
PY
"$bin" train --data "$tmp/data" --out "$tmp/two" --steps 6 "${micro[@]}" >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "already holds a run" "$tmp/out" && ok "existing run refused without --resume" || bad "existing run refused without --resume"
# --held-out: another town's loss at every checkpoint (2, 4, 6), the same
# sequences each time, in held_out.jsonl and the curves; training itself
# unchanged (its metrics equal the run without it), and a resumed run's
# held-out lines are the uninterrupted run's.
"$bin" collect --towns Harbor --weathers WetSunset --episodes 1 --max-ticks 30 --min-usable-s 1 --out "$tmp/held" >/dev/null 2>&1
"$bin" train --data "$tmp/data" --held-out "$tmp/held" --held-out-batches 2 --out "$tmp/ho" --steps 6 "${micro[@]}" >"$tmp/log" 2>&1 &&
  "$bin" train --data "$tmp/data" --held-out "$tmp/held" --held-out-batches 2 --out "$tmp/ho2" --steps 6 --stop-after 4 "${micro[@]}" >/dev/null 2>&1 &&
  "$bin" train --data "$tmp/data" --held-out "$tmp/held" --held-out-batches 2 --out "$tmp/ho2" "${micro[@]}" --resume >/dev/null 2>&1 &&
  /usr/bin/python3 - "$tmp" <<'PY' && ok "held-out loss at each checkpoint, training unchanged" || { bad "held-out loss"; tail -5 "$tmp/log"; }
import json, math, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
rows = lambda f: [json.loads(l) for l in open(f)]
h = rows(d + "/ho/held_out.jsonl")
assert [x["step"] for x in h] == [2, 4, 6], h
for x in h:
    assert math.isfinite(x["loss"]) and x["sequences"] == 4 and x["windows"] > 0, x
    assert {"action", "bev_segmentation", "kl"} <= set(x["terms"]), x
assert h[0]["loss"] != h[-1]["loss"], h  # the model changed between checkpoints
a, b = rows(d + "/one/metrics.jsonl"), rows(d + "/ho/metrics.jsonl")
assert [x["loss"] for x in a] == [x["loss"] for x in b], "held-out measurement changed training"
r = rows(d + "/ho2/held_out.jsonl")
assert [x["step"] for x in r] == [2, 4, 6], r
for x, y in zip(h, r):
    assert abs(x["loss"] - y["loss"]) <= 1e-4 * max(1, abs(x["loss"])), (x, y)
texts = {"".join(e.itertext()) for e in ET.parse(d + "/ho/curves.svg").iter() if e.tag.endswith("}text")}
assert {"training", "held out", "kl (held out)"} <= texts, sorted(texts)
PY
"$bin" train --data "$tmp/data" --held-out "$tmp/nothing" --out "$tmp/ho3" --steps 2 "${micro[@]}" >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "held-out $tmp/nothing" "$tmp/out" && [ ! -e "$tmp/ho3/checkpoints" ] && ok "--held-out not a dataset: exit 2 before any work" || { bad "--held-out not a dataset"; cat "$tmp/out"; }
"$bin" train --data "$tmp/data" --out "$tmp/three" --preset huge >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "tiny" "$tmp/out" && ok "unknown preset names the valid ones" || { bad "unknown preset"; cat "$tmp/out"; }
"$bin" train --data "$tmp/nothing" --out "$tmp/three" >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "no manifest" "$tmp/out" && ok "not a dataset" || { bad "not a dataset"; cat "$tmp/out"; }
# A truncated episode file is bad input: exit 2 naming it, no library stack.
cp -r "$tmp/data" "$tmp/cut"
victim=$(ls "$tmp/cut"/*.h5 | tail -1)
truncate -s 100000 "$victim"
"$bin" train --data "$tmp/cut" --out "$tmp/four" --steps 2 "${micro[@]}" >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "$(basename "$victim").*truncated" "$tmp/out" && ! grep -q "HDF5-DIAG" "$tmp/out" &&
  ok "truncated episode file: exit 2 naming it" || { bad "truncated episode file"; cat "$tmp/out"; }
# bench train | infer: figures with their baselines, finite and positive.
OMP_WAIT_POLICY=PASSIVE "$bin" bench infer --json "$tmp/bi.json" >"$tmp/out" 2>&1 &&
  OMP_WAIT_POLICY=PASSIVE "$bin" bench train --json "$tmp/bt.json" >>"$tmp/out" 2>&1 &&
  /usr/bin/python3 - "$tmp/bi.json" "$tmp/bt.json" <<'PY' && ok "bench infer and train" || { bad "bench infer and train"; cat "$tmp/out"; }
import json, math, sys
i, t = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert all(math.isfinite(i[k]) and i[k] > 0 for k in ("recurrent_hz", "reset_hz", "speedup")), i
assert abs(i["speedup"] - i["recurrent_hz"] / i["reset_hz"]) < 1e-6 * i["speedup"]
assert all(math.isfinite(t[k]) and t[k] > 0 for k in ("samples_per_s", "model_flops_per_s", "gemm_flops_per_s", "ratio")), t
assert t["forward_flops_per_batch"] > 1e9 and t["ratio"] < 1.5, t
assert i["threads"] == 1 and t["threads"] >= 1, (i, t)  # batch-1 inference on one thread, as MilePolicy
PY
"$bin" bench infer --preset huge >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "tiny" "$tmp/out" && ok "bench: unknown preset" || { bad "bench: unknown preset"; cat "$tmp/out"; }
[ $fail -eq 0 ] && echo "train: all checks passed" || echo "train: $fail check(s) failed"
exit $fail
