"""The ``dreamtown`` command line from an installed package (the console
script pip makes, and ``python -m dreamtown``): runs the binary that was
installed with the package, in place of this process."""

import os
import sys
from pathlib import Path


def binary():
    """The dreamtown binary: the installed package's (dreamtown/bin/), else
    $DREAMTOWN, else the build tree's beside build/python/."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "bin" / "dreamtown", os.environ.get("DREAMTOWN"),
                      here.parent.parent / "dreamtown"):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return str(candidate)
    sys.exit(f"dreamtown: no dreamtown binary in {here / 'bin'}; reinstall the package "
             "(pip install .) or set DREAMTOWN to build/dreamtown")


def main():
    exe = binary()
    # `bench python` and `python:` agents run this interpreter, which has the package.
    env = dict(os.environ, DREAMTOWN_PYTHON=sys.executable)
    os.execve(exe, [exe, *sys.argv[1:]], env)


if __name__ == "__main__":
    main()
