"""`eval --out DIR` journals each finished episode and a rerun resumes; routes
and output paths are checked before any episode is driven."""

import json
import os
import subprocess
import time

from conftest import dreamtown_bin, run_cli

SUITE = ("name: two\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 2\n"
         "route_length_m: [150, 300]\nseed: 3\nvehicles: 4\nwalkers: 4\nmax_seconds: 6\n")
AGENTS = "expert:rrtconnect,expert:prmstar"


def eval_args(suite, out, agents=AGENTS):
    return ["eval", "--agent", agents, "--suite", suite, "--repetitions", "2", "--out", out,
            "--json", f"{out}.json"]


def without_wall_clock(path):
    """A summary or an episode log with the wall-clock figures taken out."""
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in ("step_hz", "wall_s")}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x
    text = path.read_text()
    if path.suffix == ".jsonl":
        return [strip(json.loads(line)) for line in text.splitlines()]
    return strip(json.loads(text))


def test_a_killed_eval_resumes_to_the_same_results(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(SUITE)
    full = tmp_path / "full"
    run_cli(*eval_args(suite, full))
    assert not (full / "episodes.partial.jsonl").exists()  # a complete run leaves no journal

    part = tmp_path / "part"
    journal = part / "episodes.partial.jsonl"
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    p = subprocess.Popen([dreamtown_bin(), *map(str, eval_args(suite, part))],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = time.time() + 300
    while time.time() < deadline and p.poll() is None:
        if journal.exists() and len(journal.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    p.kill()
    p.wait()
    done = journal.read_text().splitlines()
    assert 3 <= len(done) < 8 and not (part / "episodes.jsonl").exists()
    # A kill in the middle of a write leaves a cut line: it is run again.
    with journal.open("a") as f:
        f.write('{"suite": "two", "ind')

    r = run_cli(*eval_args(suite, part))
    log = r.stdout + r.stderr
    assert f"resuming: {len(done)} episode(s)" in log, log
    assert "incomplete" in log
    assert not journal.exists()
    # The resumed run's results are the uninterrupted run's (but the clock).
    assert without_wall_clock(part / "episodes.jsonl") == without_wall_clock(full / "episodes.jsonl")
    assert without_wall_clock(tmp_path / "part.json") == without_wall_clock(tmp_path / "full.json")

    # Rerunning a complete run drives nothing and gives its summary to the byte.
    before = (tmp_path / "full.json").read_bytes()
    r = run_cli(*eval_args(suite, full))
    assert "resuming: 8 episode(s) of this run already finished, 0 to drive" in r.stdout + r.stderr
    assert (tmp_path / "full.json").read_bytes() == before

    # Another evaluation into the same folder is refused, and the folder kept.
    r = run_cli(*eval_args(suite, full, "expert:prmstar,expert:rrtconnect"), check=False)
    assert r.returncode == 2 and "another evaluation" in r.stderr, r.stderr
    assert len((full / "episodes.jsonl").read_text().splitlines()) == 8


def test_an_unroutable_suite_fails_before_driving(tmp_path):
    suite = tmp_path / "long.yaml"
    suite.write_text(SUITE.replace("[150, 300]", "[20000, 30000]"))
    t0 = time.time()
    r = run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--out",
                tmp_path / "o", check=False)
    assert r.returncode == 2, r.stderr
    assert "entry 0 (Harbor at ClearNoon" in r.stderr and "20000-30000 m" in r.stderr
    assert "routes between its spawn points run" in r.stderr
    assert time.time() - t0 < 30
    assert not (tmp_path / "o" / "episodes.partial.jsonl").exists()


def test_output_paths_are_checked_first(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for flag, path in (("--out", blocker / "ev"), ("--json", blocker / "s.json"),
                       ("--json", tmp_path)):
        args = ["eval", "--agent", "expert:rrtconnect", "--suite", "smoke", flag, path]
        t0 = time.time()
        r = run_cli(*args, check=False)
        assert r.returncode == 2, (flag, r.stderr)
        assert flag in r.stderr and str(path) in r.stderr, r.stderr
        assert time.time() - t0 < 10, "checked after the work"
    assert blocker.read_text() == "not a folder"
