#!/usr/bin/env bash
# One short, seeded libFuzzer run: FUZZER SEEDS WORK FINDINGS RUNS.
# WORK starts empty every time (libFuzzer adds what it finds there), so the
# run is reproducible and the checked-in seeds are only read. A crashing
# input is saved as FINDINGS/NAME-crash-... and fails the test.
set -euo pipefail
fuzzer=$1 seeds=$2 work=$3 findings=$4 runs=$5
name=$(basename "$fuzzer")
rm -rf "$work"
mkdir -p "$work" "$findings"
exec "$fuzzer" -seed=1 -runs="$runs" -timeout=30 -rss_limit_mb=3072 -print_final_stats=1 \
  -artifact_prefix="$findings/$name-" "$work" "$seeds"
