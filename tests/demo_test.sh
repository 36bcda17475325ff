#!/usr/bin/env bash
# `dreamtown demo --minutes 2`: collect, train tiny, evaluate it beside the
# shipped reference model (models/tiny-park10) and the expert, end to end
# (slow label: about 4 minutes on 2 cores).
set -u
bin="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
OMP_WAIT_POLICY=PASSIVE "$bin" demo --minutes 2 --out "$tmp/demo" --json "$tmp/s.json" >"$tmp/log" 2>&1 || { echo "FAIL demo"; tail -20 "$tmp/log"; exit 1; }
/usr/bin/python3 - "$tmp" <<'PY' || { echo "FAIL demo outputs"; exit 1; }
import json, os, sys
d = sys.argv[1]
s = json.load(open(d + "/s.json"))
agents = [a["agent"] for a in s["agents"]]
assert len(agents) == 3 and agents[0].startswith("mile:") and agents[2] == "expert:rrtconnect", agents
assert agents[1].startswith("mile:") and agents[1].endswith("models/tiny-park10/checkpoints/last.pt"), agents
for a in s["agents"]:
    assert a["episodes"] == 1 and a["step_hz"] > 0, a
assert "bev_iou" in s["agents"][0] and "bev_iou" not in s["agents"][2], s  # demo scores the decoded BEV
for f in ["run/checkpoints/last.pt", "run/curves.png", "eval/summary.md", "eval/episodes.jsonl",
          "eval/scores.png", "eval/infractions.png"]:
    assert os.path.getsize(os.path.join(d, "demo", f)) > 0, f
assert len([v for v in os.listdir(d + "/demo/eval/videos") if v.endswith(".mp4")]) == 3
PY
echo "ok   demo --minutes 2"
