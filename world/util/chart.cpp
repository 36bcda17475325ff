#include "world/util/chart.h"

#include <fcntl.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "world/util/io.h"

extern char** environ;

namespace dt {

extern const char* const kChartsScript;  // python/dreamtown/charts.py, built in

namespace {

using json = nlohmann::json;

const char* kindName(ChartPanel::Kind k) {
  switch (k) {
    case ChartPanel::Kind::Bars:
      return "bars";
    case ChartPanel::Kind::Histogram:
      return "histogram";
    case ChartPanel::Kind::Lines:
      break;
  }
  return "lines";
}

json seriesJson(const ChartSeries& s) {
  json j = {{"y", s.y}};
  if (!s.name.empty()) j["name"] = s.name;
  if (!s.x.empty()) j["x"] = s.x;
  if (!s.lo.empty()) j["lo"] = s.lo;
  if (!s.hi.empty()) j["hi"] = s.hi;
  if (!s.color.empty()) j["color"] = s.color;
  if (!s.colors.empty()) j["colors"] = s.colors;
  if (s.smooth > 1) j["smooth"] = s.smooth;
  if (s.dashed) j["dashed"] = true;
  return j;
}

std::string interpreter() {
  const char* env = std::getenv("DREAMTOWN_PYTHON");
  return env && *env ? env : DT_PYTHON;
}

// The child's stdout and stderr together, without the trailing newline.
std::string readAll(int fd) {
  std::string out;
  char buf[4096];
  for (;;) {
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n > 0) {
      out.append(buf, static_cast<size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;
    }
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

// Runs `python -c charts.py SPEC` (a name without a slash is looked up on
// PATH); its exit status, its output in `out`.
int runScript(const std::string& python, const std::string& spec, std::string* out) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw ChartError(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawn_file_actions_addclosefrom_np(&fa, 3);  // none of the job's files or sockets
  std::vector<std::string> args = {python, "-c", kChartsScript, spec};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, python.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (err != 0) {
    close(fds[0]);
    throw ChartError("no Python interpreter at " + python + " (" + std::strerror(err) +
                     "; Debian: apt install python3 python3-matplotlib)");
  }
  *out = readAll(fds[0]);
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

json Chart::toJson() const {
  json panels_json = json::array();
  for (const ChartPanel& p : panels) {
    json j = {{"kind", kindName(p.kind)}, {"title", p.title}, {"xlabel", p.xlabel},
              {"ylabel", p.ylabel},       {"log_y", p.log_y}, {"series", json::array()}};
    for (const ChartSeries& s : p.series) j["series"].push_back(seriesJson(s));
    if (!p.categories.empty()) j["categories"] = p.categories;
    if (!p.edges.empty()) j["edges"] = p.edges;
    panels_json.push_back(j);
  }
  return {{"stem", stem}, {"cols", cols}, {"panels", panels_json}};
}

void drawCharts(const std::vector<Chart>& charts) {
  namespace fs = std::filesystem;
  if (charts.empty()) return;
  json spec = {{"charts", json::array()}};
  for (const Chart& c : charts) {
    if (c.stem.empty() || c.panels.empty())
      throw std::invalid_argument("drawCharts: a chart needs a stem and a panel");
    spec["charts"].push_back(c.toJson());
  }
  std::string path = (fs::temp_directory_path() / "dreamtown-charts-XXXXXX.json").string();
  const int fd = mkstemps(path.data(), 5);
  if (fd < 0)
    throw ChartError("cannot make a file for the chart data in " +
                     fs::temp_directory_path().string() + ": " + std::strerror(errno));
  close(fd);
  std::string out;
  int status = 0;
  try {
    writeFileAtomic(path, spec.dump());
    status = runScript(interpreter(), path, &out);
  } catch (...) {
    fs::remove(path);
    throw;
  }
  fs::remove(path);
  if (status != 0)
    throw ChartError(out.empty() ? "the chart script exited " + std::to_string(status) : out);
}

bool drawChartsOrWarn(const std::vector<Chart>& charts, const std::string& redraw) {
  try {
    drawCharts(charts);
    return true;
  } catch (const std::exception& e) {  // ChartError, or a file that could not be written
    spdlog::warn("charts not drawn: {}. The figures are kept; {}", e.what(), redraw);
  }
  return false;
}

}  // namespace dt
