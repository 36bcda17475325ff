"""`eval --shard I/N` and `score --summary`: sharded runs merge into the unsharded one."""

import json

from conftest import run_cli

SUITE = ("name: two\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 2\n"
         "route_length_m: [150, 300]\nseed: 3\nvehicles: 4\nwalkers: 4\nmax_seconds: 6\n")
AGENTS = "expert:rrtconnect,expert:prmstar"


def test_shards_merge_into_the_unsharded_summary(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(SUITE)
    run_cli("eval", "--agent", AGENTS, "--suite", suite, "--repetitions", "2",
            "--out", tmp_path / "full", "--json", tmp_path / "full.json")
    logs = []
    for i in range(3):
        run_cli("eval", "--agent", AGENTS, "--suite", suite, "--repetitions", "2",
                "--shard", f"{i}/3", "--out", tmp_path / f"s{i}")
        logs += ["--log", tmp_path / f"s{i}" / "episodes.jsonl"]
    counts = [len((tmp_path / f"s{i}" / "episodes.jsonl").read_text().splitlines())
              for i in range(3)]
    assert counts == [3, 3, 2]
    # Every shard drives both agents (not one agent's episodes all in one shard).
    for i in range(3):
        agents = {json.loads(line)["agent"]
                  for line in (tmp_path / f"s{i}" / "episodes.jsonl").read_text().splitlines()}
        assert agents == set(AGENTS.split(",")), (i, agents)
    # The unsharded run's own log gives back its summary to the byte.
    run_cli("score", "--log", tmp_path / "full" / "episodes.jsonl",
            "--summary", tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == (tmp_path / "full.json").read_bytes()
    # The shards give the same summary but for the wall clock (step_hz).
    run_cli("score", *logs, "--summary", tmp_path / "merged.json")
    full, merged = (json.loads((tmp_path / f).read_text()) for f in ("full.json", "merged.json"))
    for s in (full, merged):
        for a in s["agents"]:
            a.pop("step_hz")
    assert merged == full


def test_bad_shards_exit_2(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(SUITE)
    for bad in ("3/3", "1", "a/2", "-1/2"):
        r = run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite,
                    "--shard", bad, check=False)
        assert r.returncode == 2 and "give I/N" in r.stderr, (bad, r.stderr)
    run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--repetitions", "1",
            "--shard", "0/2", "--out", tmp_path / "a")
    log = tmp_path / "a" / "episodes.jsonl"
    r = run_cli("score", "--log", log, "--log", log, "--summary", tmp_path / "x.json",
                check=False)
    assert r.returncode == 2 and "is in two logs" in r.stderr
