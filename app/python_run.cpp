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
  return (exe.parent_path() / "python").string();
}

int runPythonModule(const std::string& module, const std::vector<std::string>& args) {
  const std::string dir = pythonPackageDir();
  if (!std::filesystem::exists(std::filesystem::path(dir) / "dreamtown"))
    throw std::runtime_error("no Python package at " + dir + "/dreamtown; run `make build`");
  const char* old = std::getenv("PYTHONPATH");
  const std::string path = old && *old ? dir + ":" + old : dir;
  std::vector<std::string> argv{DT_PYTHON3, "-m", module};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    setenv("PYTHONPATH", path.c_str(), 1);
    execv(DT_PYTHON3, cargv.data());
    std::fprintf(stderr, "cannot run %s: %s\n", DT_PYTHON3, std::strerror(errno));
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
