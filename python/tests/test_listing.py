"""The package imports and its listings are the CLI's."""

import dreamtown
import pytest

from conftest import cli_json, run_cli


def test_version_is_the_cli_version():
    out = run_cli("--version").stdout
    assert dreamtown.__version__ in out


@pytest.mark.parametrize("what", ["towns", "weathers", "styles", "rigs",
                                  "planners", "suites", "agents", "blueprints",
                                  "presets"])
def test_listing_matches_cli_json(tmp_path, what):
    got = getattr(dreamtown, what)()
    assert got == cli_json(tmp_path, "list", what)["items"]
    assert got and all(set(i) == {"name", "split", "description"} for i in got)


def test_unknown_registry_is_a_value_error():
    from dreamtown import _core
    with pytest.raises(ValueError, match="valid: towns, weathers"):
        _core.registry("townz")


def test_bench_python_reports_both_ratios(tmp_path):
    out = tmp_path / "b.json"
    run_cli("bench", "python", "--steps", "5", "--repetitions", "1", "--json", out)
    import json
    j = json.loads(out.read_text())
    for k in ("python_steps_per_s", "cpp_steps_per_s", "ratio", "ratio_no_sensors"):
        assert j[k] > 0, k
    assert j["ratio"] == j["python_steps_per_s"] / j["cpp_steps_per_s"]


def test_bench_python_bad_town_exits_2():
    r = run_cli("bench", "python", "--town", "Nowhere", "--steps", "2", check=False)
    assert r.returncode == 2 and "Nowhere" in r.stderr
