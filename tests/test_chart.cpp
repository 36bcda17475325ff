// world/util/chart.h: charts drawn by matplotlib, PNG and SVG, with every label
// readable in the SVG's text; a missing interpreter or matplotlib named.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>

#include "agents/dataset/dataset.h"
#include "world/bev.h"
#include "world/command.h"
#include "world/util/chart.h"
#include "world/util/io.h"

namespace fs = std::filesystem;
using namespace dt;
using json = nlohmann::json;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("dt_chart_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

// Sets an environment variable for one scope.
struct ScopedEnv {
  std::string name;
  std::optional<std::string> old;
  ScopedEnv(const std::string& n, const std::string& value) : name(n) {
    if (const char* v = std::getenv(n.c_str())) old = v;
    setenv(n.c_str(), value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old)
      setenv(name.c_str(), old->c_str(), 1);
    else
      unsetenv(name.c_str());
  }
};

Chart sample(const fs::path& dir) {
  ChartPanel bars{
      ChartPanel::Kind::Bars, "high-level commands", "command", "frames", {}, {}, {}, false};
  for (int c = 0; c < kCommands; ++c) bars.categories.push_back(commandName(Command(c)));
  ChartSeries a, b;
  a.name = "first_agent";
  b.name = "second_agent";
  for (int c = 0; c < kCommands; ++c) {
    a.y.push_back(10.0 * (c + 1));
    a.lo.push_back(10.0 * c + 5);
    a.hi.push_back(10.0 * c + 15);
    b.y.push_back(c == 2 ? std::nan("") : 5.0 * (c + 1));
  }
  bars.series = {a, b};
  ChartPanel lines{ChartPanel::Kind::Lines, "a loss", "step", "loss", {}, {}, {}, true};
  ChartSeries l;
  l.name = "loss";
  l.smooth = 5;
  for (int i = 0; i < 100; ++i) {
    l.x.push_back(10.0 * (i + 1));  // steps 10 to 1000
    l.y.push_back(30.0 * std::exp(-i / 25.0) + 0.3);
  }
  lines.series = {l};
  return Chart{(dir / "sample").string(), 2, {bars, lines}};
}

// The SVG's text elements hold exactly `label`.
bool hasLabel(const std::string& svg, const std::string& label) {
  return svg.find(">" + label + "<") != std::string::npos;
}

}  // namespace

TEST(Chart, DrawsPngAndSvgWithEveryLabel) {
  TempDir t;
  drawCharts({sample(t.path)});
  const std::string png = readFile((t.path / "sample.png").string());
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const std::string svg = readFile((t.path / "sample.svg").string());
  for (int c = 0; c < kCommands; ++c)
    EXPECT_TRUE(hasLabel(svg, commandName(Command(c)))) << commandName(Command(c));
  for (const char* s : {"high-level commands", "command", "frames", "first_agent", "second_agent",
                        "a loss", "step", "loss", "n/a"})
    EXPECT_TRUE(hasLabel(svg, s)) << s;
  // The log axis reads 1, 3, 10, 30 (never 1e0.5); the step axis holds the
  // data's range and no more.
  for (const char* s : {"1", "3", "10", "30"}) EXPECT_TRUE(hasLabel(svg, s)) << s;
  EXPECT_EQ(svg.find(">1e0."), std::string::npos);
  EXPECT_FALSE(hasLabel(svg, "-200"));
  EXPECT_FALSE(hasLabel(svg, "1200"));
  for (const auto& f : fs::directory_iterator(t.path))
    EXPECT_EQ(f.path().string().find(".partial"), std::string::npos) << f.path();
}

TEST(Chart, EveryDatasetStatsCategoryIsLabelledInItsBevColour) {
  json stats = {{"frames_per_town", {{"Harbor", 10}, {"Maple", 20}}},
                {"frames_per_weather", {{"ClearNoon", 30}}},
                {"bev_class_frequency", json::object()},
                {"commands", {{"follow_lane", 25}, {"left", 5}}}};
  for (int k = 0; k < kBevClasses; ++k) stats["bev_class_frequency"][bevClassName(k)] = 0.1;
  for (const char* h : {"speed", "steering", "acceleration"})
    stats[h] = {{"edges", {0.0, 1.0, 2.0}}, {"counts", {3, 4}}, {"mean", 1.0}};
  const Chart c = datasetStatsChart(stats, "s");
  ASSERT_EQ(c.panels.size(), 7u);
  const ChartPanel& cls = c.panels[2];
  ASSERT_EQ(cls.categories.size(), static_cast<size_t>(kBevClasses));
  for (int k = 0; k < kBevClasses; ++k) {
    EXPECT_EQ(cls.categories[k], bevClassName(k));
    EXPECT_EQ(cls.series[0].colors[k], bevClassColor(k));
  }
  const ChartPanel& cmd = c.panels[6];
  ASSERT_EQ(cmd.categories.size(), static_cast<size_t>(kCommands));  // zeros too
  EXPECT_EQ(cmd.series[0].y[0], 25);
  EXPECT_EQ(cmd.series[0].y[3], 0);
  EXPECT_EQ(c.panels[3].kind, ChartPanel::Kind::Histogram);
  EXPECT_EQ(c.panels[3].xlabel, "speed (m/s)");
  EXPECT_EQ(bevClassColor(kBevVehicle), "#286ef0");
}

TEST(Chart, AMissingInterpreterIsNamedWithThePackage) {
  TempDir t;
  ScopedEnv env("DREAMTOWN_PYTHON", (t.path / "no-python").string());
  try {
    drawCharts({sample(t.path)});
    FAIL() << "no error";
  } catch (const ChartError& e) {
    EXPECT_NE(std::string(e.what()).find("no-python"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("python3-matplotlib"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(drawChartsOrWarn({sample(t.path)}, "try later"));  // a warning, no throw
  EXPECT_FALSE(fs::exists(t.path / "sample.png"));
}

TEST(Chart, MissingMatplotlibIsNamedWithThePackage) {
  TempDir t;
  fs::create_directories(t.path / "fake" / "matplotlib");
  std::ofstream(t.path / "fake" / "matplotlib" / "__init__.py")
      << "raise ImportError(\"No module named 'matplotlib'\")\n";
  ScopedEnv env("PYTHONPATH", (t.path / "fake").string());
  try {
    drawCharts({sample(t.path)});
    FAIL() << "no error";
  } catch (const ChartError& e) {
    EXPECT_NE(std::string(e.what()).find("matplotlib is not installed"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("apt install python3-matplotlib"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(t.path / "sample.svg"));
}

TEST(Chart, MismatchedSeriesAreRefusedByName) {
  TempDir t;
  Chart c = sample(t.path);
  c.panels[0].series[1].y.pop_back();
  try {
    drawCharts({c});
    FAIL() << "no error";
  } catch (const ChartError& e) {
    EXPECT_NE(std::string(e.what()).find("second_agent"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("5 bars for 6 categories"), std::string::npos) << e.what();
  }
}
