#!/usr/bin/env bash
# `dreamtown collect`: determinism, shards, resume after a kill, settings
# guard, bad input, and the README's h5py snippet on a fresh episode.
set -u
bin="$1"
readme="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
ok() { echo "ok   $1"; }
bad() { echo "FAIL $1"; fail=$((fail + 1)); }
run() { "$bin" collect --towns Maple,Harbor --weathers ClearNoon,WetSunset --episodes 3 --max-ticks 25 "$@" >"$tmp/log" 2>&1; }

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

# A kill mid-episode leaves a .partial and no whole file: the rerun redoes it.
victim=$(ls "$tmp/b"/*.h5 | head -1)
mv "$victim" "$victim.partial"
truncate -s 1000 "$victim.partial"
run --out "$tmp/b"
grep -q "1 episode(s) (2 already there)" "$tmp/log" && ok "rerun redoes only the lost episode" || { bad "rerun redoes only the lost episode"; cat "$tmp/log"; }
cmp -s "$victim" "$tmp/a/$(basename "$victim")" && ok "redone episode identical" || bad "redone episode identical"

# Manifest hashes match the files.
/usr/bin/python3 - "$tmp/a" <<'PY' && ok "manifest sha256" || bad "manifest sha256"
import hashlib, json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "manifest.json")))
assert len(m["episodes"]) == 3 and m["frames"] == sum(e["ticks"] for e in m["episodes"])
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
expect2 "unknown weather" "valid: ClearNoon" --weathers Foggy --episodes 1 --out "$tmp/x"
expect2 "unknown rig" "valid: front, surround6" --rig fisheye --episodes 1 --out "$tmp/x"
expect2 "unknown planner" "valid: rrtconnect" --planner astar --episodes 1 --out "$tmp/x"
expect2 "bad shard" "give I/N" --shard 3/2 --episodes 1 --out "$tmp/x"

# The README's snippet reads a collected episode with Debian's h5py.
sed -n '/<!-- snippet: load_episode -->/,/<!-- \/snippet -->/p' "$readme" | sed '1,2d;$d' | sed '$d' >"$tmp/snippet.py"
"$bin" collect --towns Harbor --weathers ClearNoon --episodes 1 --max-ticks 30 --out "$tmp/d" >/dev/null 2>&1
/usr/bin/python3 "$tmp/snippet.py" "$tmp/d"/ep000000_Harbor_ClearNoon.h5 >"$tmp/py" 2>&1 &&
  grep -q "(12, 320, 832, 3) (12, 192, 192, 8) (12, 2)" "$tmp/py" && ok "README h5py snippet" || { bad "README h5py snippet"; cat "$tmp/py"; }

[ $fail -eq 0 ] && echo "collect: all checks passed" || echo "collect: $fail check(s) failed"
exit $fail
