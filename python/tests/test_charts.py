"""dreamtown.charts: the matplotlib drawing every dreamtown chart goes through
(the binary runs the same file), from Python."""

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from dreamtown import charts


def svg_texts(path):
    return ["".join(e.itertext()) for e in ET.parse(path).iter() if e.tag.endswith("}text")]


def test_log_ticks_are_round_numbers():
    assert charts.log_ticks(0.001, 100) == [0.001, 0.01, 0.1, 1, 10, 100]
    assert charts.log_ticks(0.1, 1.0) == [0.1, 0.2, 0.5, 1.0]
    assert charts.log_ticks(0.25, 6) == [0.3, 1, 3]
    assert len(charts.log_ticks(1e-9, 1e3)) <= 8
    assert charts.log_ticks(0, 1) == [] and charts.log_ticks(2, 1) == []


def test_tick_labels_read_as_numbers():
    labels = [charts.tick_label(v) for v in (1, 10, 100, 0.1, 0.3, 0.0001, 3e-6, 2.5e6, 0, -0.5)]
    assert labels == ["1", "10", "100", "0.1", "0.3", "1e-4", "3e-6", "2.5e6", "0", "-0.5"]
    assert charts.tick_label(9.9999e-5) == "1e-4"


def test_moving_average_keeps_every_point():
    y = [1.0, 2.0, 3.0, 4.0, 5.0, math.nan, 7.0]
    m = charts.moving_average(y, 3)
    assert len(m) == len(y)
    assert m[0] == pytest.approx(1.5) and m[2] == pytest.approx(3.0)
    assert m[5] == pytest.approx(6.0)  # the NaN is left out of its own window
    g = charts.moving_average([1.0, 100.0, 1.0], 3, geometric=True)
    assert g[1] == pytest.approx(100 ** (1 / 3))


def test_draw_writes_png_and_svg_with_every_label(tmp_path):
    chart = {"stem": str(tmp_path / "c"), "cols": 2, "panels": [
        {"kind": "bars", "title": "BEV class frequency", "xlabel": "BEV class",
         "ylabel": "share of pixels", "log_y": True,
         "categories": ["background", "road", "vehicle"],
         "series": [{"y": [0.7, 0.25, 0.01], "colors": ["#141414", "#6e6e6e", "#286ef0"]}]},
        {"kind": "lines", "title": "loss", "xlabel": "step", "ylabel": "loss", "log_y": True,
         "series": [{"name": "a", "x": list(range(10, 1010, 10)),
                     "y": [5 * 0.99 ** i + 0.1 for i in range(100)], "smooth": 5},
                    {"name": "b", "x": [10, 1000], "y": [1, 2]}]}]}
    png, svg = charts.draw(chart)
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    texts = svg_texts(svg)
    for label in ("background", "road", "vehicle", "share of pixels", "BEV class", "a", "b",
                  "moving average of 5", "each logged value", "0.01", "0.1", "1"):
        assert label in texts, (label, texts)
    assert not any(t.startswith("1e0.") for t in texts)
    body = open(svg).read()
    assert "#141414" in body and "#286ef0" in body  # the BEV palette
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png", "c.svg"]
    # Drawn again: the same bytes.
    first = open(svg, "rb").read()
    charts.draw(chart)
    assert open(svg, "rb").read() == first


@pytest.mark.parametrize("change, message", [
    (lambda c: c.pop("stem"), "needs a 'stem'"),
    (lambda c: c["panels"][0].update(kind="pie"), "unknown kind 'pie'; valid: lines, bars, histogram"),
    (lambda c: c["panels"][0]["series"][0].update(y=["x"]), "holds 'x', which is not a number"),
    (lambda c: c["panels"][0]["series"][0].update(y=[1, 2]), "1 x values but 2 y values"),
    (lambda c: c.update(panels=[]), "has no panels"),
])
def test_a_bad_chart_is_a_value_error_naming_it(tmp_path, change, message):
    chart = {"stem": str(tmp_path / "c"), "panels": [
        {"kind": "lines", "title": "t", "series": [{"name": "s", "x": [1], "y": [2]}]}]}
    change(chart)
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        charts.draw(chart)
    assert not list(tmp_path.glob("c.*"))


def test_the_script_names_a_missing_matplotlib(tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"charts": [{"stem": str(tmp_path / "c"), "panels": [
        {"kind": "lines", "title": "t", "series": [{"x": [1, 2], "y": [2, 3]}]}]}]}))
    ok = subprocess.run([sys.executable, charts.__file__, str(spec)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "c.svg").exists()
    fake = tmp_path / "fake" / "matplotlib"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('No module named matplotlib')\n")
    missing = subprocess.run([sys.executable, charts.__file__, str(spec)], capture_output=True,
                             text=True, env={"PYTHONPATH": str(tmp_path / "fake")})
    assert missing.returncode == charts.MISSING_EXIT
    assert "apt install python3-matplotlib" in missing.stderr
