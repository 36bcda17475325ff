#!/usr/bin/env bash
# `dreamtown collect` and `dataset verify | stats`: determinism, shards,
# resume after a kill, settings guard, bad input, a full disk, verify naming
# damaged files, stats, and the README's h5py snippet on a fresh episode.
set -u
bin="$1"
readme="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL $1"; fail=$((fail + 1)); }
run() { "$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 3 --max-ticks 25 --min-usable-s 1 "$@" >"$tmp/log" 2>&1; }

run --out "$tmp/a" && ok "collect" || { bad "collect"; cat "$tmp/log"; }
[ "$(ls "$tmp/a"/*.h5 | wc -l)" -eq 3 ] && ok "three episodes" || bad "three episodes"
ls "$tmp/a"/*.partial >/dev/null 2>&1 && bad "no .partial left" || ok "no .partial left"
run --out "$tmp/b"
same=1
for f in "$tmp/a"/*.h5; do cmp -s "$f" "$tmp/b/$(basename "$f")" || same=0; done
[ $same -eq 1 ] && ok "same seed, same bytes" || bad "same seed, same bytes"
cmp -s "$tmp/a/manifest.json" "$tmp/b/manifest.json" && ok "same manifest" || bad "same manifest"

# Shards into one directory add up to the unsharded dataset.
run --out "$tmp/c" --shard 0/2 && run --out "$tmp/c" --shard 1/2
same=1
for f in "$tmp/a"/*.h5; do cmp -s "$f" "$tmp/c/$(basename "$f")" || same=0; done
[ $same -eq 1 ] && cmp -s "$tmp/a/manifest.json" "$tmp/c/manifest.json" && ok "shards = unsharded" || bad "shards = unsharded"

# Two processes started together on one directory divide the episodes
# (each claims one before touching its .partial): the union is the
# one-process dataset, byte for byte, manifest included.
"$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 3 --max-ticks 25 --min-usable-s 1 --out "$tmp/two" >"$tmp/log1" 2>&1 &
p1=$!
"$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 3 --max-ticks 25 --min-usable-s 1 --out "$tmp/two" >"$tmp/log2" 2>&1
rc2=$?
wait $p1
rc1=$?
same=1
for f in "$tmp/a"/*.h5; do cmp -s "$f" "$tmp/two/$(basename "$f")" || same=0; done
[ $rc1 -eq 0 ] && [ $rc2 -eq 0 ] && [ $same -eq 1 ] && cmp -s "$tmp/a/manifest.json" "$tmp/two/manifest.json" &&
  ! ls "$tmp/two"/*.partial "$tmp/two"/.ep*.lock >/dev/null 2>&1 && ok "two processes, one directory = one process" || { bad "two processes, one directory (rc $rc1 $rc2, same $same)"; cat "$tmp/log1" "$tmp/log2"; }

# A kill mid-episode leaves a .partial and no whole file: the rerun redoes it.
victim=$(ls "$tmp/b"/*.h5 | head -1)
mv "$victim" "$victim.partial"
truncate -s 1000 "$victim.partial"
run --out "$tmp/b"
grep -q "1 episode(s) (2 already there)" "$tmp/log" && ok "rerun redoes only the lost episode" || { bad "rerun redoes only the lost episode"; cat "$tmp/log"; }
cmp -s "$victim" "$tmp/a/$(basename "$victim")" && ok "redone episode identical" || bad "redone episode identical"

# An episode whose damage the manifest's hash was taken of (the old
# concurrent-writers failure) is found by its checksums, moved aside and
# collected again by a rerun.
cp -r "$tmp/a" "$tmp/r"
victim=$(ls "$tmp/r"/*.h5 | head -1)
printf 'garbage!' | dd of="$victim" bs=1 seek=300000 conv=notrunc 2>/dev/null
/usr/bin/python3 - "$tmp/r" "$victim" <<'PY'
import hashlib, json, os, sys
d, path = sys.argv[1], sys.argv[2]
m = json.load(open(os.path.join(d, "manifest.json")))
for e in m["episodes"]:
    if e["file"] == os.path.basename(path):
        e["sha256"] = hashlib.sha256(open(path, "rb").read()).hexdigest()
json.dump(m, open(os.path.join(d, "manifest.json"), "w"))
PY
"$bin" dataset verify "$tmp/r" >"$tmp/out" 2>&1 && bad "checksums find damage the hash was taken of" || ok "checksums find damage the hash was taken of"
run --out "$tmp/r"
grep -q "1 episode(s) (2 already there)" "$tmp/log" && grep -q "collected again" "$tmp/log" && [ -f "$victim.bad" ] &&
  cmp -s "$victim" "$tmp/a/$(basename "$victim")" && cmp -s "$tmp/r/manifest.json" "$tmp/a/manifest.json" &&
  ok "rerun repairs a bad episode" || { bad "rerun repairs a bad episode"; cat "$tmp/log"; }

# Manifest hashes match the files.
/usr/bin/python3 - "$tmp/a" <<'PY' && ok "manifest sha256" || bad "manifest sha256"
import hashlib, json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "manifest.json")))
assert len(m["episodes"]) == 3 and m["frames"] == sum(e["usable_frames"] for e in m["episodes"])
assert all(e["ticks"] == 25 and e["discarded"] is None for e in m["episodes"])
for e in m["episodes"]:
    assert hashlib.sha256(open(os.path.join(d, e["file"]), "rb").read()).hexdigest() == e["sha256"], e["file"]
PY

# Another dataset's directory is refused; bad input exits 2 naming the choices.
expect2() {  # name pattern args...
  local name=$1 pattern=$2
  shift 2
  "$bin" collect "$@" >"$tmp/out" 2>&1
  local rc=$?
  [ $rc -eq 2 ] && grep -qE -- "$pattern" "$tmp/out" && ok "$name" || { bad "$name (rc $rc)"; head -3 "$tmp/out"; }
}
expect2 "other settings refused" "other settings" --towns Maple --weathers ClearNoon --episodes 3 --max-ticks 25 --out "$tmp/a" --seed 9
expect2 "unknown town" "valid: train, test or Harbor" --towns Atlantis --episodes 1 --out "$tmp/x"
expect2 "unknown town style" "valid: train, test or Harbor" --towns avenue:3 --episodes 1 --out "$tmp/x"
expect2 "bad town seed" "not a valid seed" --towns grid:x --episodes 1 --out "$tmp/x"
expect2 "unknown weather" "valid: ClearNoon" --weathers Foggy --episodes 1 --out "$tmp/x"
expect2 "unknown rig" "valid: front, surround6" --rig fisheye --episodes 1 --out "$tmp/x"
expect2 "unknown planner" "valid: rrtconnect" --planner astar --episodes 1 --out "$tmp/x"
expect2 "bad shard" "give I/N" --shard 3/2 --episodes 1 --out "$tmp/x"
expect2 "empty town name" "an empty name between commas" --towns test,, --episodes 1 --out "$tmp/x"
expect2 "empty weather name" "an empty name between commas" --weathers ,ClearNoon --episodes 1 --out "$tmp/x"

expect2 "steering noise out of range" "steer-noise" --steer-noise 2 --episodes 1 --out "$tmp/x"
expect2 "branches out of range" "branches" --branches 40 --episodes 1 --out "$tmp/x"
expect2 "branch forks shorter than their lead-in" "branch-every" --branches 2 --branch-every 0.5 --episodes 1 --out "$tmp/x"
expect2 "steering noise is a setting" "other settings" --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 3 --max-ticks 25 --min-usable-s 1 --out "$tmp/a" --steer-noise 0.3

# --steer-noise: impulses on the ego's steering, recorded apart from the
# expert's action; none without it.
"$bin" collect --towns Harbor --weathers ClearNoon --episodes 1 --max-ticks 150 --min-usable-s 1 --steer-noise 0.5 --out "$tmp/noise" --json "$tmp/noise.json" >"$tmp/log" 2>&1 &&
  /usr/bin/python3 - "$tmp/noise" "$tmp/a" "$tmp/noise.json" <<'PY' && ok "steering noise" || { bad "steering noise"; tail -5 "$tmp/log"; }
import glob, h5py, json, os, sys
d, clean, res = sys.argv[1], sys.argv[2], json.load(open(sys.argv[3]))
m = json.load(open(os.path.join(d, "manifest.json")))
assert m["settings"]["steer_noise"] == 0.5, m["settings"]
assert "steer_noise" not in json.load(open(os.path.join(clean, "manifest.json")))["settings"]
f = h5py.File(os.path.join(d, m["episodes"][0]["file"]), "r")
n, speed = f["expert/steer_noise"][:], f["ego/speed"][:]
on = (n != 0).mean()
assert 0.1 < on < 0.6 and abs(on - res["steer_noise_share"]) < 0.02, (on, res)
assert abs(n).max() <= 0.5 + 1e-6 and (speed[n != 0] > 1.0).all()
for p in glob.glob(os.path.join(clean, "*.h5")):
    assert (h5py.File(p, "r")["expert/steer_noise"][:] == 0).all(), p
PY

# --vehicles / --walkers / --parked-per-km fix the traffic of every episode;
# the route and the other draws stay the episode's own.
"$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 1 --max-ticks 10 --min-usable-s 0.5 --vehicles 3 --walkers 0 --parked-per-km 12 --out "$tmp/traffic" >"$tmp/log" 2>&1 &&
  /usr/bin/python3 - "$tmp/traffic" "$tmp/a" <<'PY' && ok "traffic options" || { bad "traffic options"; tail -5 "$tmp/log"; }
import glob, h5py, json, os, sys
d, drawn = sys.argv[1], sys.argv[2]
s = json.load(open(os.path.join(d, "manifest.json")))["settings"]
assert (s["vehicles"], s["walkers"], s["parked_per_km"]) == (3, 0, 12), s
assert "vehicles" not in json.load(open(os.path.join(drawn, "manifest.json")))["settings"]
f = h5py.File(glob.glob(os.path.join(d, "ep000000_*.h5"))[0], "r")
g = h5py.File(glob.glob(os.path.join(drawn, "ep000000_*.h5"))[0], "r")
a, b = f.attrs, g.attrs
assert a["traffic_vehicles"] == 3 and a["walkers"] == 0, dict(a)
assert a["parked_cars"] >= 3 and a["parked_cars"] > b["parked_cars"], (a["parked_cars"], b["parked_cars"])
assert a["route_seed"] == b["route_seed"] and 20 <= b["walkers"] <= 60 and 20 <= b["traffic_vehicles"] <= 40
PY
expect2 "vehicles out of range" "vehicles" --vehicles 1000 --episodes 1 --out "$tmp/x"
expect2 "traffic is a setting" "other settings" --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 3 --max-ticks 25 --min-usable-s 1 --out "$tmp/a" --walkers 60

# More episodes extend a dataset: the first three are kept as they are.
"$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 4 --max-ticks 25 --min-usable-s 1 --out "$tmp/b" >"$tmp/log" 2>&1
grep -q "1 episode(s) (3 already there)" "$tmp/log" && ok "more episodes extend the dataset" || { bad "more episodes extend the dataset"; cat "$tmp/log"; }
[ "$(/usr/bin/python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['episodes']))" "$tmp/b/manifest.json")" = 4 ] && ok "manifest lists four" || bad "manifest lists four"

# A full disk (here: a file size limit) loses only the episode in flight.
cp -r "$tmp/a" "$tmp/full"
( trap '' XFSZ; ulimit -f 1500; exec "$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 4 --max-ticks 25 --min-usable-s 1 --out "$tmp/full" ) >"$tmp/out" 2>&1
rc=$?
[ $rc -eq 1 ] && grep -q "ep000003.*cannot write" "$tmp/out" && ok "full disk: clear error, exit 1" || { bad "full disk: clear error, exit 1 (rc $rc)"; cat "$tmp/out"; }
ls "$tmp/full"/*.partial >/dev/null 2>&1 && bad "full disk: partial removed" || ok "full disk: partial removed"
"$bin" dataset verify "$tmp/full" >"$tmp/out" 2>&1 && grep -q "3 episode(s)" "$tmp/out" && ok "full disk: earlier episodes intact" || { bad "full disk: earlier episodes intact"; cat "$tmp/out"; }

# verify passes a fresh dataset and names every damaged file with its reason.
"$bin" dataset verify "$tmp/a" --json "$tmp/v.json" >"$tmp/out" 2>&1 && grep -q '"ok": true' "$tmp/v.json" && ok "verify: fresh dataset ok" || { bad "verify: fresh dataset ok"; cat "$tmp/out"; }
cp -r "$tmp/a" "$tmp/e"
files=($(ls "$tmp/e"/*.h5))
truncate -s 50000 "${files[0]}"
printf 'garbage!' | dd of="${files[1]}" bs=1 seek=300000 conv=notrunc 2>/dev/null
/usr/bin/python3 - "$tmp/e" "${files[2]}" <<'PY'
import h5py, hashlib, json, os, sys
d, path = sys.argv[1], sys.argv[2]
with h5py.File(path, "r+") as f:
    f["ego/speed"][7] = float("nan")
m = json.load(open(os.path.join(d, "manifest.json")))
for e in m["episodes"]:  # a NaN is caught even when the hash was taken after it
    if e["file"] == os.path.basename(path):
        e["sha256"] = hashlib.sha256(open(path, "rb").read()).hexdigest()
json.dump(m, open(os.path.join(d, "manifest.json"), "w"))
PY
cp "${files[0]}" "$tmp/e/stray.h5"
"$bin" dataset verify "$tmp/e" --json "$tmp/v.json" >"$tmp/out" 2>&1
rc=$?
/usr/bin/python3 - "$tmp/v.json" "$(basename "${files[0]}")" "$(basename "${files[1]}")" "$(basename "${files[2]}")" <<'PY' && [ $rc -eq 1 ] && ok "verify: names truncated, corrupted, NaN and stray files" || { bad "verify: names damaged files (rc $rc)"; cat "$tmp/out"; }
import json, sys
v = json.load(open(sys.argv[1]))
bad = {b["file"]: b["reason"] for b in v["bad"]}
assert not v["ok"] and len(bad) == 4, bad
assert "sha256" in bad[sys.argv[2]] and "not a readable HDF5" in bad[sys.argv[2]], bad
assert "sha256" in bad[sys.argv[3]], bad
assert "NaN" in bad[sys.argv[4]] and "/ego/speed frame 7" in bad[sys.argv[4]], bad
assert "not in the manifest" in bad["stray.h5"], bad
PY
"$bin" dataset verify "$tmp/nothing" >"$tmp/out" 2>&1
[ $? -eq 2 ] && grep -q "no manifest" "$tmp/out" && ok "verify: not a dataset, exit 2" || bad "verify: not a dataset, exit 2"

# stats: frames per town / weather, BEV classes, histograms, a PNG.
"$bin" dataset stats "$tmp/a" --json "$tmp/s.json" --plots "$tmp/plots" >"$tmp/out" 2>&1
/usr/bin/python3 - "$tmp/s.json" <<'PY' && [ -s "$tmp/plots/stats.png" ] && ok "stats" || { bad "stats"; cat "$tmp/out"; }
import json, sys
s = json.load(open(sys.argv[1]))
assert s["frames"] == 75 and sum(s["frames_per_town"].values()) == 75, s
assert s["frames_per_weather"] == {"ClearNoon": 50, "WetSunset": 25}, s["frames_per_weather"]
assert sum(s["speed"]["counts"]) == 75 and sum(s["commands"].values()) == 75
assert 0.05 < s["bev_class_frequency"]["road"] < 0.9, s["bev_class_frequency"]
assert abs(sum(s["bev_class_frequency"][k] for k in ("background", "road")) - 1) < 0.35
# The next control by speed band, recounted here from the files themselves.
import h5py, os
m = json.load(open(os.path.join(os.path.dirname(sys.argv[1]), "a", "manifest.json")))
edges = [0.0, 0.5, 2.0, 5.0]
want = [[0, 0, 0] for _ in edges]
for e in m["episodes"]:
    if e.get("discarded"):
        continue
    h = h5py.File(os.path.join(os.path.dirname(sys.argv[1]), "a", e["file"]), "r")
    sp, act = h["ego/speed"][:], h["expert/action"][:]
    for a, b in e["usable"]:
        for f in range(a, min(b, len(act) - 1)):
            k = sum(1 for x in edges[1:] if sp[f] >= x)
            want[k][0] += 1
            want[k][1] += act[f + 1][0] > 0.2
            want[k][2] += act[f + 1][0] < -0.2
got = s["acceleration_by_speed"]
assert [g["from_mps"] for g in got] == edges and got[-1]["to_mps"] is None, got
for g, (n, up, down) in zip(got, want):
    assert g["frames"] == n, (got, want)
    if n:
        assert abs(g["accelerating"] - up / n) < 1e-9 and abs(g["braking"] - down / n) < 1e-9, (got, want)
        assert abs(g["accelerating"] + g["braking"] + g["holding"] - 1) < 1e-9, g
assert sum(g["frames"] for g in got) > 60, got
PY
# The chart: every BEV class, every command (those with no frames too) and
# each town and weather named in the SVG's text; its figures kept beside it.
/usr/bin/python3 - "$tmp/plots" <<'PY' && ok "stats chart labels" || bad "stats chart labels"
import json, sys, xml.etree.ElementTree as ET
d = sys.argv[1]
texts = {"".join(e.itertext()) for e in ET.parse(d + "/stats.svg").iter() if e.tag.endswith("}text")}
want = {"background", "road", "lane_marking", "vehicle", "pedestrian", "green_light", "yellow_light",
        "red_light_stop_sign", "follow_lane", "left", "right", "straight", "change_lane_left",
        "change_lane_right", "Maple", "Harbor", "ClearNoon", "WetSunset", "speed (m/s)", "share of pixels"}
assert want <= texts, sorted(want - texts)
assert not any(t.startswith("1e0.") for t in texts), texts
s = json.load(open(d + "/stats.json"))
assert s["frames"] == 75, s
PY
# Without matplotlib the figures are still written, the job still succeeds,
# and the warning names the package and how to draw the charts later.
mkdir -p "$tmp/nompl/matplotlib" && echo 'raise ImportError("No module named matplotlib")' >"$tmp/nompl/matplotlib/__init__.py"
PYTHONPATH="$tmp/nompl" "$bin" dataset stats "$tmp/a" --json "$tmp/s2.json" --plots "$tmp/plots_nompl" >"$tmp/out" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q "apt install python3-matplotlib" "$tmp/out" && grep -q "dreamtown plot $tmp/plots_nompl/stats.json" "$tmp/out" &&
  /usr/bin/python3 -c 'import json, sys; a, b = (json.load(open(f)) for f in sys.argv[1:]); a.pop("plots"); assert a == b' "$tmp/s.json" "$tmp/s2.json" &&
  [ -s "$tmp/plots_nompl/stats.json" ] && [ ! -e "$tmp/plots_nompl/stats.png" ] &&
  ok "stats without matplotlib: figures kept, package named" || { bad "stats without matplotlib (rc $rc)"; cat "$tmp/out"; }
"$bin" plot "$tmp/plots_nompl/stats.json" >"$tmp/out" 2>&1 && [ -s "$tmp/plots_nompl/stats.svg" ] &&
  cmp -s "$tmp/plots/stats.svg" "$tmp/plots_nompl/stats.svg" && ok "plot draws the stats chart later, the same" || { bad "plot stats later"; cat "$tmp/out"; }
PYTHONPATH="$tmp/nompl" "$bin" plot "$tmp/plots_nompl/stats.json" >"$tmp/out" 2>&1
[ $? -eq 1 ] && grep -q "charts not drawn: matplotlib is not installed" "$tmp/out" && ok "plot without matplotlib: exit 1, package named" || { bad "plot without matplotlib"; cat "$tmp/out"; }

# --all-agents: traffic vehicles that carry the rig are recorded too, each
# file from its own vehicle (its first pose is where the ego's file saw it).
"$bin" collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 8 --min-usable-s 0.5 --all-agents --out "$tmp/fleet" >"$tmp/log" 2>&1 &&
  "$bin" dataset verify "$tmp/fleet" >>"$tmp/log" 2>&1 &&
  /usr/bin/python3 - "$tmp/fleet" <<'PY' && ok "all agents" || { bad "all agents"; tail -5 "$tmp/log"; }
import glob, h5py, json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "manifest.json")))
roles = [e["role"] for e in m["episodes"]]
assert roles[0] == "ego" and roles.count("ego") == 1 and len(roles) > 5, roles
ego = h5py.File(os.path.join(d, m["episodes"][0]["file"]), "r")
n0 = ego["actors/count"][0]
rows = {int(r[0]): r for r in ego["actors/rows"][0:n0]}
for e in m["episodes"][1:]:
    f = h5py.File(os.path.join(d, e["file"]), "r")
    v = int(f.attrs["vehicle"])
    assert e["vehicle"] == v and v != int(ego.attrs["vehicle"]) and e["file"].endswith("_r1.h5")
    assert 2 * rows[v][8] < 1.9, ("a vehicle too tall for the rig was recorded", v, rows[v][8])
    assert abs(f["ego/pose"][0][0] - rows[v][2]) < 1e-3 and abs(f["ego/pose"][0][1] - rows[v][3]) < 1e-3
    assert f["cameras/front/rgb"].shape[0] == 8
PY

# A procedural town of a style (STYLE:SEED) is collected like a named one; the
# colon becomes a dash in the file name.
"$bin" collect --towns village:5 --weathers ClearNoon --episodes 1 --max-ticks 12 --min-usable-s 0.5 --out "$tmp/proc" >"$tmp/log" 2>&1 &&
  "$bin" dataset verify "$tmp/proc" >>"$tmp/log" 2>&1 &&
  /usr/bin/python3 - "$tmp/proc" <<'PY' && ok "procedural town" || { bad "procedural town"; tail -5 "$tmp/log"; }
import json, os, sys
m = json.load(open(os.path.join(sys.argv[1], "manifest.json")))
e = m["episodes"][0]
assert e["town"] == "village:5" and e["file"] == "ep000000_village-5_ClearNoon.h5", e
assert m["settings"]["towns"] == ["village:5"], m["settings"]
PY

# The README's snippet reads a collected episode with Debian's h5py.
sed -n '/<!-- snippet: load_episode -->/,/<!-- \/snippet -->/p' "$readme" | sed '1,2d;$d' | sed '$d' >"$tmp/snippet.py"
"$bin" collect --towns Harbor --weathers ClearNoon --episodes 1 --max-ticks 30 --out "$tmp/d" >/dev/null 2>&1
/usr/bin/python3 "$tmp/snippet.py" "$tmp/d"/ep000000_Harbor_ClearNoon.h5 >"$tmp/py" 2>&1 &&
  grep -q "(12, 320, 832, 3) (12, 192, 192, 8) (12, 2)" "$tmp/py" && ok "README h5py snippet" || { bad "README h5py snippet"; cat "$tmp/py"; }

[ $fail -eq 0 ] && echo "collect: all checks passed" || echo "collect: $fail check(s) failed"
exit $fail
