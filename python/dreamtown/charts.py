"""Draws dreamtown's charts with matplotlib: each chart a PNG and an SVG.

A chart is a dict (the JSON the C++ side writes, docs/architecture.md):

    {"stem": "run/curves", "cols": 3, "panels": [
        {"kind": "lines" | "bars" | "histogram", "title": str,
         "xlabel": str, "ylabel": str, "log_y": bool,
         "categories": [str],      # bars: one label per bar group
         "edges": [float],         # histogram: bin edges, one more than counts
         "series": [{"name": str, "x": [...], "y": [...],
                     "lo": [...], "hi": [...],  # an interval per bar or point (whiskers)
                     "color": "#rrggbb", "colors": ["#rrggbb", ...],  # or "C0"..."C9"
                     "smooth": int,          # lines: moving-average window
                     "dashed": bool}]}]}

draw(chart) writes STEM.png and STEM.svg (each through STEM.*.partial, then
renamed). The file runs on its own too, as the dreamtown binary runs it:
python3 charts.py SPEC.json draws every chart in SPEC's "charts" list.
Exit 3 there means matplotlib is missing.
"""

import json
import math
import os
import sys

MISSING_EXIT = 3
PANEL_INCHES = (5.2, 3.6)
DPI = 110


def _floats(values, what):
    """A list of numbers (JSON null as NaN) as floats; ValueError naming `what`."""
    if not isinstance(values, list):
        raise ValueError(f"{what} must be a list of numbers")
    out = []
    for v in values:
        if v is None:
            out.append(math.nan)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append(float(v))
        else:
            raise ValueError(f"{what} holds {v!r}, which is not a number")
    return out


def moving_average(y, window, geometric=False):
    """Centred mean of each point's `window` neighbours (fewer at the ends);
    NaN points are left out. With geometric=True, the mean of the logs."""
    import numpy as np

    v = np.asarray(y, dtype=float)
    if geometric:
        v = np.where(v > 0, np.log(np.where(v > 0, v, 1.0)), np.nan)
    ok = np.isfinite(v)
    c = np.concatenate([[0.0], np.cumsum(np.where(ok, v, 0.0))])
    k = np.concatenate([[0], np.cumsum(ok)])
    i = np.arange(len(v))
    h = max(int(window), 1) // 2
    a, b = np.maximum(0, i - h), np.minimum(len(v), i + h + 1)
    n = k[b] - k[a]
    m = np.where(n > 0, (c[b] - c[a]) / np.maximum(n, 1), np.nan)
    return np.exp(m) if geometric else m


def log_ticks(lo, hi):
    """Ticks for a log axis from lo to hi: powers of ten, with 3s (0.1, 0.3,
    1) or 2s and 5s between them when the axis spans few decades."""
    if not (lo > 0 and hi > lo):
        return []
    decades = math.log10(hi / lo)
    choices = ([1], [1, 3], [1, 2, 5], [1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9])
    start = 0 if decades > 2.5 else 1 if decades > 1.2 else 2
    for mantissas in choices[start:]:
        ticks = []
        for e in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1):
            for m in mantissas:
                t = float(f"{m * 10.0 ** e:.6g}")
                if lo * (1 - 1e-9) <= t <= hi * (1 + 1e-9):
                    ticks.append(t)
        if len(ticks) >= 3 or mantissas[-1] == 9:
            if len(ticks) > 8:  # many decades: every other power of ten
                step = math.ceil(len(ticks) / 7)
                ticks = ticks[::step]
            return ticks
    return []


def tick_label(v):
    """1, 10, 100, 0.1, 0.03; 1e5 and 3e-5 beyond (never 1e0.5)."""
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e5:
        return f"{v:.4g}"
    e = math.floor(math.log10(a))
    m = float(f"{v / 10.0 ** e:.3g}")
    if abs(m) >= 10:  # 9.999e-5 rounds up to 10e-5
        m, e = m / 10, e + 1
    return f"{m:g}e{e}"


def _log_axis(ax, values):
    """A log y axis over the positive values, labelled with log_ticks."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    pos = [v for v in values if math.isfinite(v) and v > 0]
    if not pos:
        return
    lo, hi = min(pos), max(pos)
    if hi / lo < 1.5:
        lo, hi = lo / 1.25, hi * 1.25
    pad = (hi / lo) ** 0.04
    ax.set_yscale("log")
    ax.set_ylim(lo / pad, hi * pad)
    ticks = log_ticks(lo / pad, hi * pad)
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: tick_label(v)))
    ax.yaxis.set_minor_locator(NullLocator())


def _plain_axis(axis):
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    axis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))
    axis.set_major_formatter(FuncFormatter(lambda v, _: tick_label(float(f"{v:.10g}"))))


def _legend(ax, handles):
    if len(handles) > 1:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize="small", frameon=False, borderaxespad=0.0)


def _outlined(colour):
    """A dark edge for a line too pale to see on white (the BEV's lane marking)."""
    from matplotlib import colors, patheffects

    r, g, b = colors.to_rgb(colour)
    if 0.299 * r + 0.587 * g + 0.114 * b < 0.8:
        return None
    return [patheffects.withStroke(linewidth=3.2, foreground="#555555")]


def _lines(ax, p):
    handles, ys, xs = [], [], []
    smoothed = 0
    for i, s in enumerate(p["series"]):
        what = f"panel '{p['title']}': series '{s.get('name', i)}'"
        x = _floats(s.get("x", []), what + " x")
        y = _floats(s.get("y", []), what + " y")
        if len(x) != len(y):
            raise ValueError(f"{what} has {len(x)} x values but {len(y)} y values")
        if not x:
            continue
        if p.get("log_y"):
            y = [v if v > 0 else math.nan for v in y]
        colour = s.get("color") or f"C{i % 10}"
        window = int(s.get("smooth", 0) or 0)
        name = s.get("name", "")
        if window > 1 and len(y) > 2:
            smoothed = window
            ax.plot(x, y, color=colour, alpha=0.3, linewidth=0.8)
            (h,) = ax.plot(x, moving_average(y, window, geometric=bool(p.get("log_y"))),
                           color=colour, linewidth=1.6, label=name)
        else:
            outline = _outlined(colour)
            (h,) = ax.plot(x, y, color=colour, linewidth=1.4, label=name,
                           linestyle="--" if s.get("dashed") else "-",
                           marker="o" if len(x) <= 12 else None, markersize=4,
                           markeredgecolor="#555555" if outline else colour,
                           path_effects=outline)
        lo, hi = s.get("lo", []), s.get("hi", [])
        if lo or hi:
            lo, hi = _floats(lo, what + " lo"), _floats(hi, what + " hi")
            if len(lo) != len(x) or len(hi) != len(x):
                raise ValueError(f"{what}: give lo and hi for each of its {len(x)} points")
            ax.errorbar(x, y, yerr=[[max(0.0, a - b) for a, b in zip(y, lo)],
                                    [max(0.0, b - a) for a, b in zip(y, hi)]],
                        fmt="none", ecolor=colour, elinewidth=1.0, capsize=3)
        if name:
            handles.append(h)
        xs += x
        ys += y
    fx = [v for v in xs if math.isfinite(v)]
    if fx and max(fx) > min(fx):
        ax.set_xlim(min(fx), max(fx))
    _plain_axis(ax.xaxis)
    if p.get("log_y"):
        _log_axis(ax, ys)
    else:
        _plain_axis(ax.yaxis)
    if smoothed:  # the legend says which line is which
        from matplotlib.lines import Line2D

        handles += [Line2D([], [], color="#888888", alpha=0.3, linewidth=0.8,
                           label="each logged value"),
                    Line2D([], [], color="#888888", linewidth=1.6,
                           label=f"moving average of {smoothed}")]
    _legend(ax, handles)


def _rotate(ax, labels, slots):
    """Category labels turned 35 degrees when they would not fit side by side."""
    longest = max((len(line) for s in labels for line in s.split("\n")), default=0)
    if longest * len(labels) > slots or longest > 10:
        for t in ax.get_xticklabels():
            t.set_rotation(35)
            t.set_ha("right")
            t.set_rotation_mode("anchor")


def _bars(ax, p):
    import numpy as np

    cats = p.get("categories", [])
    series = p["series"]
    n = max(len(series), 1)
    width = 0.8 / n
    handles, tops = [], [0.0]
    for i, s in enumerate(series):
        what = f"panel '{p['title']}': series '{s.get('name', i)}'"
        y = np.asarray(_floats(s.get("y", []), what + " y"))
        if len(y) != len(cats):
            raise ValueError(f"{what} has {len(y)} bars for {len(cats)} categories")
        x = np.arange(len(cats)) + (i - (n - 1) / 2) * width
        colours = s.get("colors") or s.get("color") or f"C{i % 10}"
        if isinstance(colours, list) and len(colours) != len(cats):
            raise ValueError(f"{what} has {len(colours)} colours for {len(cats)} categories")
        h = ax.bar(x, np.nan_to_num(y), width=width * 0.95, color=colours,
                   edgecolor="#333333", linewidth=0.5, label=s.get("name", ""))
        tops += [v for v in y if np.isfinite(v)]
        if s.get("lo") is not None and s.get("hi") is not None:
            lo = np.asarray(_floats(s["lo"], what + " lo"))
            hi = np.asarray(_floats(s["hi"], what + " hi"))
            if len(lo) != len(y) or len(hi) != len(y):
                raise ValueError(f"{what}: lo and hi need one value per bar")
            ok = np.isfinite(y) & np.isfinite(lo) & np.isfinite(hi)
            if ok.any():
                ax.errorbar(x[ok], y[ok], yerr=[np.maximum(y[ok] - lo[ok], 0),
                                                np.maximum(hi[ok] - y[ok], 0)],
                            fmt="none", ecolor="#222222", elinewidth=1.0, capsize=3)
                tops += list(hi[ok])
        for xi, yi in zip(x, y):  # bars that cannot be seen, said in words
            word = "n/a" if not np.isfinite(yi) else "0" if p.get("log_y") and yi <= 0 else ""
            if word:
                ax.text(xi, 0.01, word, ha="center", va="bottom", fontsize=7, color="#555555",
                        transform=ax.get_xaxis_transform())
        if s.get("name"):
            handles.append(h)
    ax.set_xticks(np.arange(len(cats)))
    ax.set_xticklabels(cats)
    ax.set_xlim(-0.5, len(cats) - 0.5)
    if not any(t > 0 for t in tops):  # an empty panel is a result: say it
        ax.text(0.5, 0.5, "every value is 0", transform=ax.transAxes, ha="center",
                va="center", color="#555555")
    if p.get("log_y"):
        _log_axis(ax, tops)
    else:
        top = max(tops)
        ax.set_ylim(0, top * 1.05 if top > 0 else 1)
        _plain_axis(ax.yaxis)
    _rotate(ax, cats, 44)
    _legend(ax, handles)


def _histogram(ax, p):
    edges = _floats(p.get("edges", []), f"panel '{p['title']}': edges")
    if len(edges) < 2:
        raise ValueError(f"panel '{p['title']}': a histogram needs two or more edges")
    for i, s in enumerate(p["series"]):
        y = _floats(s.get("y", []), f"panel '{p['title']}': counts")
        if len(y) != len(edges) - 1:
            raise ValueError(f"panel '{p['title']}': {len(y)} counts for {len(edges)} edges")
        widths = [b - a for a, b in zip(edges, edges[1:])]
        ax.bar(edges[:-1], y, width=widths, align="edge", color=s.get("color") or f"C{i % 10}",
               edgecolor="#333333", linewidth=0.4, label=s.get("name", ""))
    ax.set_xlim(edges[0], edges[-1])
    _plain_axis(ax.xaxis)
    _plain_axis(ax.yaxis)


KINDS = {"lines": _lines, "bars": _bars, "histogram": _histogram}


def draw(chart):
    """Writes chart["stem"] + ".png" and ".svg"; returns the two paths."""
    # A bare Figure draws with the format's own canvas: no pyplot, no backend
    # switched, and the caller's rcParams left as they are.
    import matplotlib

    if not isinstance(chart, dict) or not chart.get("stem"):
        raise ValueError("a chart needs a 'stem' (the path its files share, without extension)")
    panels = chart.get("panels") or []
    if not panels:
        raise ValueError(f"chart '{chart['stem']}' has no panels")
    cols = max(1, min(int(chart.get("cols", 2)), len(panels)))
    rows = math.ceil(len(panels) / cols)
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "dreamtown",
                                "font.size": 9, "axes.titlesize": 10}):
        return _render(chart, panels, cols, rows)


def _render(chart, panels, cols, rows):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(PANEL_INCHES[0] * cols, PANEL_INCHES[1] * rows), dpi=DPI,
                 layout="constrained")
    for k, p in enumerate(panels):
        kind = p.get("kind", "lines")
        if kind not in KINDS:
            raise ValueError(f"panel {k} of '{chart['stem']}': unknown kind '{kind}'; "
                             f"valid: {', '.join(KINDS)}")
        p = dict(p, title=p.get("title", f"panel {k}"), series=p.get("series") or [])
        ax = fig.add_subplot(rows, cols, k + 1)
        KINDS[kind](ax, p)
        ax.set_title(p["title"], loc="left")
        ax.set_xlabel(p.get("xlabel", ""))
        ax.set_ylabel(p.get("ylabel", ""))
        ax.grid(True, axis="y", color="#dddddd", linewidth=0.6)
        ax.set_axisbelow(True)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    out = []
    stem = str(chart["stem"])
    for ext, meta in (("png", {"Software": None}), ("svg", {"Date": None})):
        path = f"{stem}.{ext}"
        try:
            fig.savefig(path + ".partial", format=ext, metadata=meta)
            os.replace(path + ".partial", path)
        finally:
            if os.path.exists(path + ".partial"):
                os.remove(path + ".partial")
        out.append(path)
    return out


def main(argv):
    if len(argv) != 1:
        print("usage: charts.py SPEC.json (a JSON object with a 'charts' list)", file=sys.stderr)
        return 2
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print(f"matplotlib is not installed for {sys.executable} "
              "(Debian: apt install python3-matplotlib)", file=sys.stderr)
        return MISSING_EXIT
    try:
        with open(argv[0]) as f:
            spec = json.load(f)
        for chart in spec["charts"]:
            draw(chart)
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"{argv[0]}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
