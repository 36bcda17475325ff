#!/usr/bin/env bash
# The CLI's contract for bad input (exit 2, one line naming the valid choices)
# and its JSON / PNG outputs (written whole, never left as .partial).
set -u
bin="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
pass=0
check() {  # name expected_rc pattern cmd...
  local name=$1 want=$2 pattern=$3
  shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ "$rc" -ne "$want" ] || ! grep -qE -- "$pattern" "$tmp/out" "$tmp/err"; then
    echo "FAIL $name: rc=$rc (want $want), pattern '$pattern'"
    sed 's/^/  | /' "$tmp/err" | head -5
    fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
}
check unknown-town 2 "valid: Harbor, Maple, Bayview, Ringwood, Metro, Orbit" "$bin" town --town Atlantis
check bad-seed 2 "--seed: 'abc' is not a valid seed" "$bin" town --town Harbor --seed abc
check negative-seed 2 "not a valid seed" "$bin" town --town Harbor --seed -3
check bad-style-seed 2 "not a valid seed" "$bin" town --town grid:xyz
check unknown-weather 2 "valid: ClearNoon, WetNoon, HardRainNoon, ClearSunset, SoftRainSunset" "$bin" bench sim --weather Foggy --ticks 1
check unknown-precision 2 "precision.*fp32 or bf16" "$bin" bench train --precision fp8
check unknown-list 2 "valid: towns, weathers" "$bin" list gadgets
check unknown-flag 2 "see --help" "$bin" town --town Harbor --colour red
check unknown-rig 2 "valid: front, surround6" "$bin" render --town Harbor --rig fisheye --out "$tmp/r"
check render-bad-weather 2 "unknown weather 'Dusk'" "$bin" render --town Harbor --weather Dusk --out "$tmp/r"
check render 0 "wrote" "$bin" render --town Maple --weather WetSunset --rig front --ticks 5 --vehicles 5 --walkers 5 --out "$tmp/r"
check list-rigs 0 "surround6" "$bin" list rigs
odr="$(dirname "$0")/data/opendrive"
check odr-town 0 '"style": "opendrive"' "$bin" town --town "$odr/junction4.xodr" --map "$tmp/j4.png"
check odr-missing 2 "nowhere.xodr: cannot open the OpenDRIVE file" "$bin" town --town "$tmp/nowhere.xodr"
sed 's|<line/>|<clothoid/>|' "$odr/straight.xodr" >"$tmp/bad.xodr"
check odr-bad-geometry 2 "bad.xodr:7: <clothoid>: unknown geometry 'clothoid'; valid: line, arc" "$bin" town --town "$tmp/bad.xodr"
check odr-export 0 "OpenDRIVE written to" "$bin" town --town Maple --xodr "$tmp/maple.xodr"
check odr-reimport 0 "\"lanes\": $("$bin" town --town Maple 2>/dev/null | grep -oE '"lanes": [0-9]+' | grep -oE '[0-9]+')," "$bin" town --town "$tmp/maple.xodr"
check odr-export-folder 2 "is a folder; give a file name" "$bin" town --town Maple --xodr "$tmp"
cp "$odr/junction4.xodr" "$tmp/"
printf 'name: odr\ntowns: [junction4.xodr]\nweathers: [ClearNoon]\n' >"$tmp/odr_suite.yaml"
check odr-suite 2 "asks for a route of 500-2000 m" "$bin" eval --agent expert:rrtconnect --suite "$tmp/odr_suite.yaml" --out "$tmp/odr_ev"
printf 'route_length_m: [50, 250]\nvehicles: 2\nwalkers: 2\n' >>"$tmp/odr_suite.yaml"
check odr-eval 0 "expert:rrtconnect \\| 3 \\| [0-9.]+ \\[" "$bin" eval --agent expert:rrtconnect --suite "$tmp/odr_suite.yaml" --out "$tmp/odr_ev"
check list-planners 0 "sst" "$bin" list planners
printf '%s\n' '{"route_length_m": 1000, "distance_completed_m": 1000, "outside_lanes_m": 0, "status": "completed", "infractions": [{"type": "collision_vehicle", "t": 12.5}]}' \
  '{"route_length_m": 800, "distance_completed_m": 200, "outside_lanes_m": 20, "status": "failed", "infractions": [{"type": "route_deviation", "t": 40}]}' >"$tmp/log.jsonl"
check score 0 "2 routes, 1.20 km" "$bin" score --log "$tmp/log.jsonl" --json "$tmp/score.json"
printf '%s\n' '{"route_length_m": 100, "distance_completed_m": 50, "outside_lanes_m": 0, "status": "failed", "infractions": [{"type": "jaywalking"}]}' >"$tmp/bad.jsonl"
check score-bad-type 2 "line 1: unknown infraction type 'jaywalking'; valid: collision_pedestrian" "$bin" score --log "$tmp/bad.jsonl"
printf '%s\n' '{"route_length_m": 100,' >"$tmp/trunc.jsonl"
check score-truncated 2 "line 1: not JSON" "$bin" score --log "$tmp/trunc.jsonl"
check score-missing 2 "cannot read --log" "$bin" score --log "$tmp/nope.jsonl"
check eval-bad-agent 2 "valid agents are expert:<planner>" "$bin" eval --agent autopilot --suite smoke
check eval-bad-planner 2 "unknown planner 'astar'; valid: rrtconnect" "$bin" eval --agent expert:astar --suite smoke
check eval-bad-suite 2 "unknown suite 'moon'; valid: smoke, train, test" "$bin" eval --agent expert:rrtconnect --suite moon
check eval-smoke 0 "expert:rrtconnect" "$bin" eval --agent expert:rrtconnect,expert:prmstar --suite smoke --repetitions 2 --out "$tmp/ev" --json "$tmp/ev.json"
check score-of-eval 0 "4 routes" "$bin" score --log "$tmp/ev/episodes.jsonl" --json "$tmp/evscore.json"
# The charts eval --out draws (matplotlib): every agent, the suite and the
# infraction types named in the SVG's text; `plot` draws them again, anywhere.
svg_has() {  # file, then labels that must be among its text elements
  local f=$1
  shift
  /usr/bin/python3 - "$f" "$@" <<'PY'
import sys, xml.etree.ElementTree as ET
texts = {"".join(e.itertext()) for e in ET.parse(sys.argv[1]).iter() if e.tag.endswith("}text")}
missing = [w for w in sys.argv[2:] if w not in texts]
assert not missing, (sys.argv[1], missing, sorted(texts))
PY
}
svg_has "$tmp/ev/scores.svg" expert:rrtconnect expert:prmstar smoke "driving score (%)" "route completion (%)" &&
  svg_has "$tmp/ev/infractions.svg" pedestrian vehicle static red_light stop_sign "infractions per km" &&
  [ -s "$tmp/ev/scores.png" ] && pass=$((pass + 1)) || { echo "FAIL eval charts"; fail=$((fail + 1)); }
check plot-eval 0 "plots/scores.svg" "$bin" plot "$tmp/ev" --out "$tmp/plots"
cmp -s "$tmp/ev/scores.svg" "$tmp/plots/scores.svg" && pass=$((pass + 1)) || { echo "FAIL plot draws eval's charts again, to the byte"; fail=$((fail + 1)); }
check plot-summary 0 "scores.png" "$bin" plot "$tmp/ev.json" --out "$tmp/plots2"
check plot-missing 2 "'$tmp/nope' does not exist" "$bin" plot "$tmp/nope"
check plot-not-a-source 2 "valid: a training run \\(holds metrics.jsonl\\)" "$bin" plot "$tmp"
echo '{"x": 1}' >"$tmp/other.json"
check plot-other-json 2 "other.json is not a file charts come from" "$bin" plot "$tmp/other.json"
check list-suites 0 "test +test" "$bin" list suites
check help 0 "Subcommands" "$bin" --help
check town-help 0 "--map" "$bin" town --help
check list-towns 0 "Metro +test" "$bin" list towns --json "$tmp/towns.json"
check list-weathers 0 "CloudyNoon +test" "$bin" list weathers
check town 0 '"strongly_connected": true' "$bin" town --town Maple --json "$tmp/maple.json" --map "$tmp/maple.png"
check procedural 0 '"style": "radial"' "$bin" town --town radial:5

python3 - "$tmp" <<'PY' || fail=$((fail + 1))
import json, sys, os
d = sys.argv[1]
items = json.load(open(f"{d}/towns.json"))["items"]
assert len(items) >= 6 and {i["split"] for i in items} == {"train", "test"}, items
t = json.load(open(f"{d}/maple.json"))
for k in ["name", "seed", "style", "split", "road_length_m", "lanes", "junctions", "signalized_junctions",
          "roundabouts", "crosswalks", "buildings", "strongly_connected", "spawn_points"]:
    assert k in t, k
assert t["name"] == "Maple" and t["split"] == "train" and t["lanes"] > 50
png = open(f"{d}/maple.png", "rb").read(8)
assert png == b"\x89PNG\r\n\x1a\n"
assert not [f for f in os.listdir(d) if f.endswith(".partial")]
r = f"{d}/r"
for f in ["front_rgb.png", "front_depth.png", "front_semantic.png", "front_instance.png", "bev.png", "route.png",
          "sheet.png", "frame.json"]:
    assert os.path.getsize(f"{r}/{f}") > 100, f
fr = json.load(open(f"{r}/frame.json"))
cam = fr["cameras"][0]
assert cam["name"] == "front" and cam["width"] == 832 and cam["height"] == 320
assert abs(cam["intrinsics"][0][2] - 416) < 1e-9 and len(cam["extrinsics"]) == 4
assert not [f for f in os.listdir(r) if f.endswith(".partial")]
sc = json.load(open(f"{d}/score.json"))
# Route 1: completed, one vehicle collision: RC 100, IP 0.6, DS 60.
# Route 2: 25 % done, 10 % of it outside lanes: RC 25, IP 0.9, DS 22.5.
assert [round(x["driving_score"], 6) for x in sc["routes"]] == [60.0, 22.5], sc["routes"]
assert abs(sc["driving_score"]["mean"] - 41.25) < 1e-9 and abs(sc["driving_score"]["std"] - 18.75) < 1e-9
assert abs(sc["route_completion"]["mean"] - 62.5) < 1e-9 and abs(sc["infraction_penalty"]["mean"] - 0.75) < 1e-9
ev = json.load(open(f"{d}/ev.json"))
assert ev["suite"] == "smoke" and [a["agent"] for a in ev["agents"]] == ["expert:rrtconnect", "expert:prmstar"]
for a in ev["agents"]:
    for k in ["episodes", "driving_score", "route_completion", "infraction_penalty", "reward", "normalized_reward",
              "infractions_per_km", "km_driven", "step_hz"]:
        assert k in a, k
    assert set(a["infractions_per_km"]) == {"pedestrian", "vehicle", "static", "red_light", "stop_sign", "off_road"}
# score recomputes what eval reported, route by route
es = json.load(open(f"{d}/evscore.json"))
lines = [json.loads(l) for l in open(f"{d}/ev/episodes.jsonl")]
assert len(lines) == 4 and len(es["routes"]) == 4
for l, r in zip(lines, es["routes"]):
    assert abs(l["driving_score"] - r["driving_score"]) < 1e-9, (l, r)
assert os.path.getsize(f"{d}/ev/summary.md") > 50
PY
[ $? -eq 0 ] && pass=$((pass + 1))
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
