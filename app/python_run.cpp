#include "app/python_run.h"

#include <pybind11/embed.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "app/bridge/python_agent.h"

namespace dt::app {

std::string pythonPackageDir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the dreamtown binary: " + ec.message());
  // The build tree: build/dreamtown beside build/python/dreamtown/. An
  // installed package (pip): SITE/dreamtown/bin/dreamtown, so SITE.
  const auto build_tree = exe.parent_path() / "python";
  const auto installed = exe.parent_path().parent_path();
  if (!std::filesystem::exists(build_tree / "dreamtown") &&
      std::filesystem::exists(installed / "__init__.py"))
    return installed.parent_path().string();
  return build_tree.string();
}

std::string pythonInterpreter() {
  // Set by the installed package's `dreamtown` command: the interpreter it
  // was installed into.
  const char* given = std::getenv("DREAMTOWN_PYTHON");
  return given && *given ? given : DT_PYTHON3;
}

int runPythonModule(const std::string& module, const std::vector<std::string>& args) {
  const std::string dir = pythonPackageDir();
  if (!std::filesystem::exists(std::filesystem::path(dir) / "dreamtown"))
    throw std::runtime_error("no Python package at " + dir + "/dreamtown; run `make build`");
  const char* old = std::getenv("PYTHONPATH");
  const std::string path = old && *old ? dir + ":" + old : dir;
  const std::string python = pythonInterpreter();
  std::vector<std::string> argv{python, "-m", module};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    setenv("PYTHONPATH", path.c_str(), 1);
    execv(python.c_str(), cargv.data());
    std::fprintf(stderr, "cannot run %s: %s\n", python.c_str(), std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

namespace {
std::unique_ptr<pybind11::scoped_interpreter> interpreter;
}

void finishPython() {
  // Before exit: modules loaded into it (torch) would have run their static
  // destructors first, and finalising after them crashes.
  interpreter.reset();
}

AgentKind embeddedPythonAgents() {
  // One interpreter for the process, finalised by finishPython().
  if (!interpreter) {
    interpreter = std::make_unique<pybind11::scoped_interpreter>();
    pybind11::module_::import("sys").attr("path").attr("insert")(0, pythonPackageDir());
  }
  return dt::py::pythonFileAgents();
}

}  // namespace dt::app
