#!/usr/bin/env bash
# The learned agent closed loop: a micro MILE checkpoint trained here drives
# (recurrent, reset and with imagination) beside the expert in one `eval`
# run; every agent meets the identical episode; bad mile: specs exit 2.
set -u
bin="$1"
source "$(dirname "$0")/micro_model.sh"
"$bin" collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 30 --min-usable-s 1 --out "$tmp/data" >/dev/null 2>&1 || { echo "FAIL collect"; exit 1; }
micro+=(--picture-every 0)
"$bin" train --data "$tmp/data" --out "$tmp/run" --steps 2 "${micro[@]}" >"$tmp/log" 2>&1 && ok "train micro" || { bad "train micro"; tail -5 "$tmp/log"; }
[ -s "$tmp/run/dataset.json" ] && grep -q '"rig": "front"' "$tmp/run/dataset.json" && ok "run records its rig" || bad "run records its rig"
cat >"$tmp/suite.yaml" <<'YAML'
name: mile_smoke
towns: [Harbor]
weathers: [ClearNoon]
route_length_m: [150, 400]
max_seconds: 3
YAML
ck="$tmp/run/checkpoints/last.pt"
"$bin" eval --agent "mile:$ck,mile:$ck?mode=reset,mile:$ck?imagine=0.3,expert:rrtconnect" --suite "$tmp/suite.yaml" \
  --repetitions 1 --out "$tmp/ev" --video --bev-iou >"$tmp/eval.log" 2>&1 && ok "eval mile + expert" || { bad "eval mile + expert"; tail -5 "$tmp/eval.log"; }
n=$(ls "$tmp/ev/videos"/*.mp4 2>/dev/null | wc -l)
[ "$n" -eq 4 ] && [ -z "$(ls "$tmp/ev/videos" | grep partial)" ] && ok "one MP4 per episode" || bad "one MP4 per episode ($n)"
for f in "$tmp/ev/videos"/*.mp4; do [ "$(stat -c %s "$f")" -gt 10000 ] || bad "video $f is empty"; done
/usr/bin/python3 - "$tmp/ev" <<'PY' && ok "identical episodes, finite scores" || bad "identical episodes, finite scores"
import json, math, sys
eps = [json.loads(l) for l in open(sys.argv[1] + "/episodes.jsonl")]
assert len(eps) == 4, len(eps)
assert len({(e["town"], e["weather"], e["route_seed"], round(e["route_length_m"], 6), e["traffic_vehicles"]) for e in eps}) == 1, eps
for e in eps:
    assert math.isfinite(e["driving_score"]) and math.isfinite(e["reward"]), e
    assert e["video"].endswith(".mp4"), e["video"]
    if e["agent"].startswith("mile:"):
        assert e["ticks"] == 30, e["ticks"]  # max_seconds 3 at 10 Hz
        b = e["bev_iou"]  # --bev-iou: every tick's decoded BEV against the label
        assert b["ticks"] == 30, b
        assert all(0 <= b[k] <= 1 for k in ("road", "lane_marking", "vehicle", "pedestrian")), b
        assert (b["imagined_ticks"] > 0) == e["agent"].endswith("imagine=0.3"), (e["agent"], b)
    else:
        assert "bev_iou" not in e, e
s = json.load(open(sys.argv[1] + "/summary.json"))
assert [a["agent"].split("?")[-1][-7:] for a in s["agents"]] == ["last.pt", "e=reset", "ine=0.3", "rrtconnect"[-7:]], [a["agent"] for a in s["agents"]]
assert all(a["step_hz"] > 0 for a in s["agents"])
assert [("bev_iou" in a) for a in s["agents"]] == [True, True, True, False]
assert "Decoded BEV against the ground truth" in open(sys.argv[1] + "/summary.md").read()
PY
"$bin" eval-bev --agent "mile:$ck" --data "$tmp/data" --context 1 --horizon 2 --sequences 64 --json "$tmp/bev.json" >"$tmp/bev.log" 2>&1 && ok "eval-bev" || { bad "eval-bev"; tail -3 "$tmp/bev.log"; }
/usr/bin/python3 - "$tmp/bev.json" <<'PY' && ok "eval-bev JSON" || bad "eval-bev JSON"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["classes"] == ["road", "lane_marking", "vehicle", "pedestrian"], j["classes"]
assert len(j["future"]) == 2 and all(len(r) == 4 for r in j["future"]) and j["sequences"] >= 2
assert all(0 <= x <= 1 for x in j["observed"] + j["future_mean"] + j["future_own_actions"])
assert len(j["future_own_actions"]) == 4, j["future_own_actions"]
n = j["near"]  # FIERY's 30 m x 30 m around the ego, clipped to our grid
assert n["metres"] == 30 and len(n["observed"]) == 4 and len(n["future_mean"]) == 4, n
assert all(0 <= x <= 1 for x in n["observed"] + n["future_mean"]), n
assert 0 <= j["vpq_vehicle"] <= 1 and 0 <= n["vpq_vehicle"] <= 1 and len(j["vpq_vehicle_steps"]) == 3, j
# With one context frame nothing is fed back yet: stepping it alone gives the sequence's action.
own, seq = j["own_actions_l1"], j["action_l1"]
assert all(abs(own[k] - seq[k]) < 1e-5 for k in ("acceleration", "steering")), (own, seq)
b = j["baseline_l1_steering"]
assert b["zero"] >= 0 and b["repeat_last"] == 0, b  # no previous action within one frame
assert j["bev"] is True
o = j["obstacle_ahead"]  # frames with a vehicle or walker in the lane ahead
assert 0 <= o["frames"] <= j["sequences"] * j["context"], o
assert abs(o["share"] - o["frames"] / (j["sequences"] * j["context"])) < 1e-9, o
assert all(o["action_l1"][k] >= 0 for k in ("acceleration", "steering")), o
p = j["pull_away"]  # frames where the expert accelerates from (nearly) at rest
# The micro episode starts at rest and the expert pulls away (all its windows are sampled).
assert p["below_mps"] == 0.5 and 0 < p["frames"] <= j["sequences"] * j["context"], p
assert abs(p["share"] - p["frames"] / (j["sequences"] * j["context"])) < 1e-9, p
assert p["action_l1"]["acceleration"] >= 0, p
assert p["expert_mean_acceleration"] > 0, p  # the expert accelerates there
# With one context frame nothing is fed back: its own actions are the sequence's.
assert abs(p["own_actions_mean_acceleration"] - p["mean_acceleration"]) < 1e-5, p
PY
# loss.action_obstacle_weight (not MILE): training logs each step's share of
# frames with an obstacle ahead.
"$bin" train --data "$tmp/data" --out "$tmp/obstacle" --steps 2 --log-every 1 "${micro[@]}" --set loss.action_obstacle_weight=4 >"$tmp/ob.log" 2>&1 &&
  grep -q "lane ahead" "$tmp/ob.log" &&
  /usr/bin/python3 - "$tmp/obstacle/metrics.jsonl" "$tmp/run/metrics.jsonl" <<'PY' && ok "train weighs the frames with an obstacle ahead" || { bad "train weighs the frames with an obstacle ahead"; tail -3 "$tmp/ob.log"; }
import json, math, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 2, lines
assert all(0 <= l["obstacle_frames"] <= 1 and math.isfinite(l["terms"]["action"]) for l in lines), lines
assert all("obstacle_frames" not in json.loads(l) for l in open(sys.argv[2])), "logged without the weight"
PY
# A model without imagined BEV (single_frame) gets its policy scored alone.
"$bin" train --data "$tmp/data" --out "$tmp/sf" --steps 2 "${micro[@]}" --set ablation.single_frame=true --set sequence.length=1 >"$tmp/sf.log" 2>&1 &&
  "$bin" eval-bev --agent "mile:$tmp/sf/checkpoints/last.pt" --data "$tmp/data" --context 2 --horizon 1 --sequences 2 --json "$tmp/sf.json" >"$tmp/sf.log" 2>&1 &&
  /usr/bin/python3 - "$tmp/sf.json" <<'PY' && ok "eval-bev scores a single-frame policy" || { bad "eval-bev scores a single-frame policy"; tail -3 "$tmp/sf.log"; }
import json, math, sys
j = json.load(open(sys.argv[1]))
assert j["bev"] is False and "observed" not in j and j["sequences"] >= 2, j
# No state: stepping frame by frame gives the sequence's actions.
own, seq = j["own_actions_l1"], j["action_l1"]
assert all(math.isfinite(seq[k]) and abs(own[k] - seq[k]) < 1e-5 for k in own), (own, seq)
assert j["baseline_l1_steering"]["repeat_last"] >= 0
PY
# loss.obstacle_gap (not MILE): training logs the term; eval-bev scores the head in metres.
"$bin" train --data "$tmp/data" --out "$tmp/gap" --steps 2 --log-every 1 "${micro[@]}" --set loss.obstacle_gap=1 >"$tmp/gap.log" 2>&1 &&
  "$bin" eval-bev --agent "mile:$tmp/gap/checkpoints/last.pt" --data "$tmp/data" --context 2 --horizon 1 --sequences 2 --json "$tmp/gap.json" >"$tmp/gap.log" 2>&1 &&
  grep -q "gap head" "$tmp/gap.log" &&
  /usr/bin/python3 - "$tmp/gap.json" "$tmp/bev.json" "$tmp/gap/metrics.jsonl" <<'PY' && ok "eval-bev scores the gap head" || { bad "eval-bev scores the gap head"; tail -3 "$tmp/gap.log"; }
import json, math, sys
j, plain = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
g = j["gap_head"]
assert 0 <= g["recall"] <= 1 and 0 <= g["false_alarm"] <= 1 and 0 <= g["l1_m"] <= 25.6, g
assert "gap_head" not in plain, plain
lines = [json.loads(l) for l in open(sys.argv[3])]
assert len(lines) == 2 and all(math.isfinite(l["terms"][k]) for l in lines for k in ("obstacle_ahead", "obstacle_gap")), lines
PY
# loss.lifted (not MILE): eval-bev scores the lifted grid's own head too.
"$bin" train --data "$tmp/data" --out "$tmp/lifted" --steps 2 "${micro[@]}" --set loss.lifted=0.5 >"$tmp/lifted.log" 2>&1 &&
  "$bin" eval-bev --agent "mile:$tmp/lifted/checkpoints/last.pt" --data "$tmp/data" --context 2 --horizon 1 --sequences 2 --json "$tmp/lifted.json" >"$tmp/lifted.log" 2>&1 &&
  grep -q "lifted grid's head" "$tmp/lifted.log" &&
  /usr/bin/python3 - "$tmp/lifted.json" "$tmp/bev.json" <<'PY' && ok "eval-bev scores the lifted grid's head" || { bad "eval-bev scores the lifted grid's head"; tail -3 "$tmp/lifted.log"; }
import json, sys
j, plain = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert len(j["lifted"]) == 4 and len(j["near"]["lifted"]) == 4, j
assert all(0 <= x <= 1 for x in j["lifted"] + j["near"]["lifted"]), j
assert "lifted" not in plain and "lifted" not in plain["near"], plain
PY
# policy.reads_lifted (not MILE): the policy reads the head's window; it drives
# closed loop (recurrent, reset, imagining) and eval-bev reports how its action
# answers an edited read.
rl="$tmp/reads_lifted/checkpoints/last.pt"
"$bin" train --data "$tmp/data" --out "$tmp/reads_lifted" --steps 2 "${micro[@]}" --set loss.lifted=0.5 --set policy.reads_lifted=true >"$tmp/rl.log" 2>&1 &&
  "$bin" eval --agent "mile:$rl,mile:$rl?mode=reset,mile:$rl?imagine=0.3" --suite "$tmp/suite.yaml" --repetitions 1 --out "$tmp/ev_rl" >>"$tmp/rl.log" 2>&1 &&
  "$bin" eval-bev --agent "mile:$rl" --data "$tmp/data" --context 2 --horizon 1 --sequences 2 --json "$tmp/rl.json" >>"$tmp/rl.log" 2>&1 &&
  grep -q "its read of the lifted head edited" "$tmp/rl.log" &&
  /usr/bin/python3 - "$tmp/rl.json" "$tmp/lifted.json" "$tmp/ev_rl" <<'PY' && ok "a policy reading the lifted head drives and is probed" || { bad "a policy reading the lifted head drives and is probed"; tail -5 "$tmp/rl.log"; }
import json, math, sys
j, lifted = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
r = j["lifted_read_response"]
assert all(math.isfinite(r[k][a]) for k in ("car_ahead", "no_vehicles") for a in ("acceleration", "steering")), r
assert r["car_ahead"]["steering"] >= 0 and r["no_vehicles"]["steering"] >= 0, r
# A freshly built policy reads its input with random weights: the edit moves it.
assert abs(r["car_ahead"]["acceleration"]) + r["car_ahead"]["steering"] > 0, r
assert "lifted_read_response" not in lifted, lifted
eps = [json.loads(l) for l in open(sys.argv[3] + "/episodes.jsonl")]
assert len(eps) == 3 and all(e["ticks"] == 30 and math.isfinite(e["driving_score"]) for e in eps), eps
PY
# --ceiling: the perfect lift of the cameras' own classes and depth, the same
# whatever the weights (the plain and the lifted micro runs share a geometry).
for r in run lifted; do
  "$bin" eval-bev --agent "mile:$tmp/$r/checkpoints/last.pt" --data "$tmp/data" --context 2 --horizon 1 --sequences 2 --ceiling --json "$tmp/ceil_$r.json" >"$tmp/ceil.log" 2>&1 || { bad "eval-bev --ceiling ($r)"; tail -3 "$tmp/ceil.log"; }
done
grep -q "perfect lift, cells in view" "$tmp/ceil.log" &&
  /usr/bin/python3 - "$tmp/ceil_run.json" "$tmp/ceil_lifted.json" "$tmp/bev.json" <<'PY' && ok "eval-bev --ceiling" || bad "eval-bev --ceiling"
import json, sys
a, b, plain = (json.load(open(f)) for f in sys.argv[1:])
c = a["ceiling"]
for k in ("iou", "reach", "in_view"):
    assert len(c[k]) == 4 and all(0 <= x <= 1 for x in c[k]), c
assert len(a["near"]["ceiling"]) == 4 and len(a["observed_in_view"]) == 4, a
assert c == b["ceiling"], (c, b["ceiling"])  # the weights do not enter it
# The camera sees the road ahead: some of the label's road, and much of it where it looks.
assert 0 < c["reach"][0] < 1 and c["in_view"][0] > c["iou"][0] > 0, c
assert "ceiling" not in plain and "observed_in_view" not in plain, plain
PY
# loss.camera_segmentation (not MILE): training reads the semantic images and
# logs the term, and eval-bev scores the head per camera class.
"$bin" train --data "$tmp/data" --out "$tmp/camera" --steps 2 "${micro[@]}" --set loss.camera_segmentation=0.5 >"$tmp/camera.log" 2>&1 &&
  grep -q '"camera_segmentation"' "$tmp/camera/metrics.jsonl" &&
  "$bin" eval-bev --agent "mile:$tmp/camera/checkpoints/last.pt" --data "$tmp/data" --context 2 --horizon 1 --sequences 2 --json "$tmp/camera.json" >"$tmp/camera.log" 2>&1 &&
  grep -q "camera head, observed" "$tmp/camera.log" &&
  /usr/bin/python3 - "$tmp/camera.json" "$tmp/bev.json" <<'PY' && ok "camera head: trained and scored by eval-bev" || { bad "camera head: trained and scored by eval-bev"; tail -3 "$tmp/camera.log"; }
import json, sys
j, plain = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
c = j["camera"]
assert c["classes"][4] == "vehicle" and len(c["iou"]) == 7, c
assert all(0 <= x <= 1 for x in c["iou"]) and max(c["iou"]) > 0, c
assert "camera" not in plain, plain
PY
"$bin" eval-bev --agent "mile:$ck" --data "$tmp/data" --context 1 --horizon 2 --sequences 64 --json "$tmp/bev2.json" >/dev/null 2>&1
cmp -s "$tmp/bev.json" "$tmp/bev2.json" && ok "eval-bev gives the same figures every run" || bad "eval-bev gives the same figures every run"
# The charts: curves at the end of training; imagination (one checkpoint at
# two ratios, IoU per class) and scores beside the evaluation.
/usr/bin/python3 - "$tmp" <<'PY' && ok "charts: curves, imagination, scores" || bad "charts: curves, imagination, scores"
import os, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
def texts(f):
    return {"".join(e.itertext()) for e in ET.parse(f).iter() if e.tag.endswith("}text")}
for f in ("run/curves.png", "ev/imagination.png", "ev/scores.png", "ev/infractions.png"):
    assert os.path.getsize(os.path.join(d, f)) > 1000, f
c = texts(d + "/run/curves.svg")
assert {"total loss (weighted)", "learning rate", "step", "action", "kl"} <= c, sorted(c)
i = texts(d + "/ev/imagination.svg")
assert {"share of each 2 s imagined", "driving score (%)", "IoU", "road, run", "vehicle, run"} <= i, sorted(i)
s = texts(d + "/ev/scores.svg")
assert {"mile:run", "mile:run?mode=reset", "mile:run?imagine=0.3", "expert:rrtconnect", "mile_smoke"} <= s, sorted(s)
PY
expect2() {  # name, then the agent spec; exit 2 and the message names the choices
  local name="$1" spec="$2" want="$3"
  "$bin" eval --agent "$spec" --suite smoke >"$tmp/err" 2>&1
  local rc=$?
  [ $rc -eq 2 ] && grep -q -- "$want" "$tmp/err" && ok "$name" || { bad "$name (rc $rc)"; cat "$tmp/err"; }
}
"$bin" eval --agent expert:rrtconnect --suite smoke --video >"$tmp/err" 2>&1
[ $? -eq 2 ] && grep -q -- "--video needs --out" "$tmp/err" && ok "--video without --out" || bad "--video without --out"
expect2 "missing checkpoint" "mile:$tmp/nope/checkpoints/last.pt" "does not exist"
expect2 "unknown mode" "mile:$ck?mode=fast" "valid: recurrent, reset"
expect2 "imagine out of range" "mile:$ck?imagine=0.9" "\[0, 0.6\]"
expect2 "unknown option" "mile:$ck?speed=2" "valid: mode, imagine"
expect2 "imagine with reset" "mile:$ck?mode=reset&imagine=0.2" "needs mode=recurrent"
# collect --learner (DAgger): the micro checkpoint drives half the time in
# segments, the frames record the expert's action (the applied steering minus
# it as expert/steer_noise), and a run trains on both datasets at once.
"$bin" collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 100 --min-usable-s 1 --seed 3 \
  --learner "mile:$ck" --out "$tmp/dag" --json "$tmp/dag.json" >"$tmp/dag.log" 2>&1 &&
  /usr/bin/python3 - "$tmp/dag" "$tmp/dag.json" "mile:$ck" <<'PY' && ok "collect --learner" || { bad "collect --learner"; tail -5 "$tmp/dag.log"; }
import h5py, json, os, sys
d, res, spec = sys.argv[1], json.load(open(sys.argv[2])), sys.argv[3]
m = json.load(open(os.path.join(d, "manifest.json")))
assert m["settings"]["learner"] == spec and m["settings"]["learner_share"] == 0.5, m["settings"]
assert m["cleaning"]["before_violation_s"] == 0, m["cleaning"]
assert 0 < res["learner_share"] < 1, res  # 100 ticks: a few segments of 2-6 s
f = h5py.File(os.path.join(d, m["episodes"][0]["file"]), "r")
off = f["expert/steer_noise"][:]
assert len(off) == 100 and (off != 0).any(), off  # the learner steers otherwise than the expert
drove, label = f["ego/applied_action"][:], f["expert/action"][:]
assert abs(drove[:, 1] - (label[:, 1] + off)).max() < 1e-5  # applied steering = expert's + offset
# Where the learner drove, its acceleration is not the expert's (checked on the learner's frames).
assert (abs(drove[off != 0, 0] - label[off != 0, 0]) > 1e-3).any()
PY
expect2collect() {
  local name="$1" want="$2"
  shift 2
  "$bin" collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 20 --out "$tmp/x" "$@" >"$tmp/err" 2>&1
  local rc=$?
  [ $rc -eq 2 ] && grep -q -- "$want" "$tmp/err" && ok "$name" || { bad "$name (rc $rc)"; cat "$tmp/err"; }
}
expect2collect "--learner not a mile: spec" "give mile:" --learner expert:rrtconnect
expect2collect "--learner without a checkpoint" "does not exist" --learner "mile:$tmp/nope/checkpoints/last.pt"
expect2collect "--learner with --steer-noise" "give one way" --learner "mile:$ck" --steer-noise 0.2
"$bin" train --data "$tmp/data,$tmp/dag" --out "$tmp/both" --steps 1 "${micro[@]}" >"$tmp/both.log" 2>&1 &&
  /usr/bin/python3 - "$tmp/both/dataset.json" "$tmp/data" "$tmp/dag" <<'PY' && ok "train on two datasets" || { bad "train on two datasets"; tail -5 "$tmp/both.log"; }
import json, os, sys
j = json.load(open(sys.argv[1]))
m = [json.load(open(os.path.join(d, "manifest.json"))) for d in sys.argv[2:]]
assert j["data"] == ",".join(os.path.abspath(d) for d in sys.argv[2:]), j["data"]
assert j["frames"] == sum(x["frames"] for x in m), (j["frames"], [x["frames"] for x in m])
PY
echo "$fail failure(s)"
[ $fail -eq 0 ]
