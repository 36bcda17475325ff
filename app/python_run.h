// Runs a module of the Python package (build/python/dreamtown) with the
// interpreter it was built for: commands whose work is done in Python
// (`bench python` steps the Env from a Python loop).
#pragma once

#include <string>
#include <vector>

#include "eval/evaluate.h"

namespace dt::app {

// The folder that holds the package: python/ beside the dreamtown binary in
// the build tree; the site-packages folder of an installed package (pip
// puts the binary in dreamtown/bin/).
std::string pythonPackageDir();
// The interpreter for the package's modules: $DREAMTOWN_PYTHON (the installed
// package's command sets it to its own), else the one it was built for.
std::string pythonInterpreter();
// `python3 -m MODULE ARGS...` with the package on PYTHONPATH; its exit code.
int runPythonModule(const std::string& module, const std::vector<std::string>& args);

// `python:FILE.py:Class` agents for `eval`: an interpreter embedded in this
// process (started on first use; the package beside the binary importable,
// and the agent file's folder first on sys.path).
AgentKind embeddedPythonAgents();
// Finalises that interpreter, if one was started; no Python agent may be used after.
void finishPython();

}  // namespace dt::app
