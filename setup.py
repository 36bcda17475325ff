"""The build behind `pip install .` (pyproject.toml): CMake builds the
extension dreamtown._core and the dreamtown binary for the interpreter that
runs pip, and both go into the package, beside its Python modules.

DREAMTOWN_BUILD_DIR=DIR uses an already configured CMake build tree (`make
build`'s build/, as the wheel test does) instead of one of its own under
build/pip/: it is built (nothing to do when it is up to date) and must be
built for this interpreter's ABI. CMAKE_BUILD_PARALLEL_LEVEL sets the jobs.
"""

import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def version():
    """The one version: CMakeLists.txt's project(dreamtown VERSION x.y.z)."""
    text = (ROOT / "CMakeLists.txt").read_text()
    m = re.search(r"project\(\s*dreamtown\s+VERSION\s+([0-9][0-9.]*)", text)
    if not m:
        sys.exit("setup.py: no project(dreamtown VERSION ...) in CMakeLists.txt")
    return m.group(1)


def build_dir():
    """The CMake build tree: $DREAMTOWN_BUILD_DIR, else build/pip/cpXY."""
    given = os.environ.get("DREAMTOWN_BUILD_DIR")
    if given:
        return Path(given).resolve(), True
    return ROOT / "build" / "pip" / f"cp{sys.version_info[0]}{sys.version_info[1]}", False


def cmake_cache(build_dir, key):
    cache = build_dir / "CMakeCache.txt"
    for line in cache.read_text().splitlines():
        if line.startswith(key + ":"):
            return line.split("=", 1)[1]
    return None


class CMakeBuild(build_ext):
    """Builds the CMake targets _core and dreamtown; copies them into the
    package (dreamtown/_core*.so, dreamtown/bin/dreamtown)."""

    def run(self):
        suffix = sysconfig.get_config_var("EXT_SUFFIX")
        build_dir, given = BUILD
        if given:
            if not (build_dir / "CMakeCache.txt").exists():
                sys.exit(f"DREAMTOWN_BUILD_DIR={build_dir}: not a configured CMake build tree "
                         "(no CMakeCache.txt); run `make build`, or leave it unset")
        else:
            if not (build_dir / "CMakeCache.txt").exists():
                gen = ["-G", "Ninja"] if shutil.which("ninja") else []
                subprocess.check_call(["cmake", "-S", str(ROOT), "-B", str(build_dir), *gen,
                                       "-DCMAKE_BUILD_TYPE=Release",
                                       f"-DPython3_EXECUTABLE={sys.executable}"])
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.check_call(["cmake", "--build", str(build_dir), "--target", "_core",
                               "dreamtown", "-j", jobs])
        core = build_dir / "python" / "dreamtown" / f"_core{suffix}"
        if not core.exists():
            built = sorted(p.name for p in (build_dir / "python" / "dreamtown").glob("_core*"))
            sys.exit(f"{build_dir} is built for another Python ({', '.join(built) or 'no _core'}; "
                     f"its interpreter {cmake_cache(build_dir, 'Python3_EXECUTABLE')}); "
                     f"{sys.executable} needs _core{suffix}: leave DREAMTOWN_BUILD_DIR unset")
        for ext in self.extensions:
            target = Path(self.get_ext_fullpath(ext.name))
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(core, target)
            binary = target.parent / "bin" / "dreamtown"
            binary.parent.mkdir(exist_ok=True)
            shutil.copy2(build_dir / "dreamtown", binary)

    def get_outputs(self):
        outputs = super().get_outputs()
        return outputs + [str(Path(p).parent / "bin" / "dreamtown") for p in outputs]


# setuptools' own files (its build folders, the egg-info) go beside CMake's,
# not into the source tree.
BUILD = build_dir()
BUILD[0].mkdir(parents=True, exist_ok=True)
setup(
    version=version(),
    ext_modules=[Extension("dreamtown._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": str(BUILD[0] / "setuptools")},
             "egg_info": {"egg_base": str(BUILD[0])}},
)
