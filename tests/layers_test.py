#!/usr/bin/env python3
"""The layers of docs/architecture.md, checked.

1. Every `#include "folder/..."` under the source folders points to the same
   layer or a lower one, in the order of LAYERS (a folder is a layer; a
   sub-folder is a layer of its own, below or above its parent's files).
2. Every folder that holds sources is in LAYERS.
3. No two source files include each other, directly or round a longer loop
   (a file's .h, .cpp and _impl.h count as one module).
4. No source file (tests included) is over 650 lines.
5. With --closure FILE NAME...: the link closure CMake wrote for a target
   names none of the given libraries. With --ldd BINARY NAME...: `ldd BINARY`
   lists no shared library NAME.so*.

Each violation is printed as FILE:LINE (or the target) with what it reaches;
the exit code is 1 when there is any.
"""
import argparse
import os
import re
import subprocess
import sys

LAYERS = ["world/util", "world", "world/opendrive", "world/towns", "world/render", "planners",
          "agents/dataset", "agents", "agents/collect", "learning/config", "learning/data",
          "learning/model", "learning", "learning/agent", "eval", "bench", "app/bridge", "app",
          "python"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
SOURCES = (".h", ".hpp", ".cpp", ".cc")


def layer_of(path):
    """The layer a repository path belongs to, or None (tests, third-party)."""
    best = None
    for name in LAYERS:
        if path == name or path.startswith(name + "/"):
            if best is None or len(name) > len(best):
                best = name
    return best


def sources(root):
    for top in ("world", "planners", "agents", "learning", "eval", "bench", "app", "python"):
        for d, _, files in os.walk(os.path.join(root, top)):
            for f in sorted(files):
                if f.endswith(SOURCES):
                    yield os.path.relpath(os.path.join(d, f), root)


def includes(root, path):
    with open(os.path.join(root, path), encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if m and "/" in m.group(1):
                yield n, m.group(1)


def check_layers(root):
    bad = []
    for path in sources(root):
        own = layer_of(path)
        for n, inc in includes(root, path):
            target = layer_of(inc)
            if own is None or target is None:
                continue
            if LAYERS.index(target) > LAYERS.index(own):
                bad.append(f"{path}:{n}: includes {inc}, a higher layer ({target} above {own})")
    return bad


def check_folders(root):
    """Every folder holding sources is a layer of its own: a new folder is placed."""
    folders = sorted({os.path.dirname(p) for p in sources(root)})
    return [f"{d}/: a source folder that is not in LAYERS (place it in the order)"
            for d in folders if d not in LAYERS]


MAX_LINES = 650


def check_sizes(root):
    """No source file over MAX_LINES lines: a longer one is cut along its parts."""
    bad = []
    paths = list(sources(root))
    for d, _, files in os.walk(os.path.join(root, "tests")):
        paths += [os.path.relpath(os.path.join(d, f), root) for f in files if f.endswith(SOURCES)]
    for path in sorted(paths):
        with open(os.path.join(root, path), encoding="utf-8") as f:
            n = sum(1 for _ in f)
        if n > MAX_LINES:
            bad.append(f"{path}: {n} lines, over {MAX_LINES}: cut it along its parts")
    return bad


def module(path):
    """A file's module: X.h, X.cpp and a private X_impl.h are one."""
    stem = os.path.splitext(path)[0]
    return stem[:-len("_impl")] if stem.endswith("_impl") else stem


def check_cycles(root):
    edges = {}
    where = {}
    for path in sources(root):
        a = module(path)
        for n, inc in includes(root, path):
            b = module(inc)
            if b != a and os.path.exists(os.path.join(root, inc)):
                edges.setdefault(a, set()).add(b)
                where.setdefault((a, b), f"{path}:{n}")
    bad = []
    state = {}

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                loop = stack[stack.index(nxt):] + [nxt]
                hops = ", ".join(where[(loop[i], loop[i + 1])] for i in range(len(loop) - 1))
                bad.append("include loop " + " -> ".join(loop) + " (" + hops + ")")
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [])
    return bad


def check_closure(path, forbidden):
    with open(path, encoding="utf-8") as f:
        lines = [l.strip() for l in f if l.strip()]
    target, deps = lines[0], lines[1:]
    return [f"{target} links {d} (matches '{pat}')" for d in deps for pat in forbidden
            if pat in d]


def check_ldd(binary, patterns):
    out = subprocess.run(["ldd", binary], capture_output=True, text=True, check=True).stdout
    libs = [l.split()[0] for l in out.splitlines() if l.strip()]
    return [f"{binary} loads {lib} (matches '{pat}')" for lib in libs for pat in patterns
            if os.path.basename(lib).startswith(pat + ".")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", help="the repository's top folder")
    ap.add_argument("--closure", nargs="+", metavar=("FILE", "NAME"),
                    help="a link-closure file, then library names it must not hold")
    ap.add_argument("--ldd", nargs="+", metavar=("BINARY", "PATTERN"),
                    help="a binary, then shared-library names it must not load")
    a = ap.parse_args()
    bad = (check_folders(a.root) + check_layers(a.root) + check_cycles(a.root) +
           check_sizes(a.root))
    if a.closure:
        bad += check_closure(a.closure[0], a.closure[1:])
    if a.ldd:
        bad += check_ldd(a.ldd[0], a.ldd[1:])
    for b in bad:
        print(b)
    print(f"layers: {len(bad)} violation(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
