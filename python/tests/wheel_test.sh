#!/usr/bin/env bash
# `pip install .` as a user would, offline, reusing the configured build
# tree: a wheel built into a scratch venv, installed, imported from outside
# the source tree, an Env stepped, the installed `dreamtown` command run,
# then uninstalled with nothing left behind.
# Usage: wheel_test.sh SOURCE_DIR BUILD_DIR PYTHON
set -euo pipefail
src=$1 build=$2 python=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$python" -m venv --system-site-packages "$tmp/venv"
pip=("$tmp/venv/bin/python" -m pip --disable-pip-version-check --no-cache-dir)

cd "$src"
DREAMTOWN_BUILD_DIR=$build "${pip[@]}" wheel --no-build-isolation --no-deps --no-index \
  -w "$tmp/wheels" . >"$tmp/wheel.log" 2>&1 || { cat "$tmp/wheel.log"; exit 1; }
wheel=$(ls "$tmp"/wheels/dreamtown-*.whl)
version=$(sed -n 's/^project(dreamtown VERSION \([0-9.]*\).*/\1/p' "$src/CMakeLists.txt")
[[ $(basename "$wheel") == dreamtown-$version-* ]] || { echo "wheel $wheel is not version $version"; exit 1; }
"${pip[@]}" install --no-index --no-deps "$wheel" >"$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; exit 1; }

cd "$tmp"
env -u PYTHONPATH -u DREAMTOWN "$tmp/venv/bin/python" - "$tmp/venv" "$version" <<'PY'
import sys
import numpy as np
import dreamtown
venv, version = sys.argv[1:]
assert dreamtown.__file__.startswith(venv), dreamtown.__file__
assert dreamtown.__version__ == version, dreamtown.__version__
env = dreamtown.Env(town="Harbor", rig=None, vehicles=2, walkers=2, max_seconds=1)
obs, info = env.reset(seed=0)
obs, reward, terminated, truncated, info = env.step(np.float32([0.5, 0.0]))
assert info["tick"] == 1 and env.observation_space.contains(obs)
vec = dreamtown.VectorEnv(num_envs=2, town="Harbor", rig=None, vehicles=2, walkers=2)
obs, _ = vec.reset(seed=0)
assert obs["ego"]["pose"].shape == (2, 6)
vec.close()
print("imported and stepped from", dreamtown.__file__)
PY
for cmd in "$tmp/venv/bin/dreamtown --version" "$tmp/venv/bin/python -m dreamtown --version"; do
  got=$(env -u PYTHONPATH -u DREAMTOWN $cmd)
  [[ $got == "$version" ]] || { echo "$cmd printed '$got', expected $version"; exit 1; }
done
# The installed command finds the installed package (bench python runs it).
env -u PYTHONPATH -u DREAMTOWN "$tmp/venv/bin/dreamtown" bench python --help >/dev/null

"${pip[@]}" uninstall -y dreamtown >/dev/null
left=$(find "$tmp/venv" -iname '*dreamtown*')
[[ -z $left ]] || { echo "left behind after uninstall:"; echo "$left"; exit 1; }
echo "wheel $(basename "$wheel"): built, installed, imported, run, uninstalled"
