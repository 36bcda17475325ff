// Counterfactual data (agents/collect/branches.h): `collect --branches` forks
// an expert episode and records each branch as its own file, linked to its
// parent in the manifest; the lead-in is the parent's, bit for bit, then the
// branch's actions drive; verify, stats and Sequences read them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "agents/collect/branches.h"
#include "agents/collect/collect.h"
#include "agents/dataset/dataset.h"
#include "learning/data/sequences.h"
#include "world/episode_file.h"
#include "world/util/input_error.h"

namespace dt {
namespace {

namespace fs = std::filesystem;

CollectOptions options(const std::string& out) {
  CollectOptions o;
  o.towns = {"Maple"};
  o.weathers = {"ClearNoon"};
  o.episodes = 1;
  o.max_ticks = 90;
  o.min_usable_s = 1;
  o.branches = 5;
  o.branch_every_s = 3;
  o.branch_horizon_s = 2;
  o.branch_lead_s = 1;
  o.out = out;
  return o;
}

struct Dir {
  std::string path;
  explicit Dir(const std::string& name)
      : path((fs::temp_directory_path() / (name + std::to_string(::getpid()))).string()) {
    fs::remove_all(path);
  }
  ~Dir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

const std::string& dataset() {
  static const Dir dir{"dt_branches_test_"};
  static const bool made = [] {
    collect(options(dir.path));
    return true;
  }();
  (void)made;
  return dir.path;
}

std::vector<float> floats(const EpisodeReader& r, const std::string& name, size_t frame) {
  const std::vector<uint8_t> b = r.frame(name, frame);
  std::vector<float> v(b.size() / sizeof(float));
  std::memcpy(v.data(), b.data(), b.size());
  return v;
}

void eachForkGivesItsBranchesLinkedToTheirParent() {
  const Manifest m = readManifest(dataset());
  // Forks at 3 s and 6 s (ticks 30 and 60); one at 9 s would end after the 90 ticks.
  std::map<uint64_t, std::vector<std::string>> forks;
  const ManifestEpisode* parent = nullptr;
  for (const ManifestEpisode& e : m.episodes) {
    if (e.role == "ego") parent = &e;
    if (e.role != "branch") continue;
    EXPECT_EQ(e.parent, "ep000000_Maple_ClearNoon.h5");
    EXPECT_EQ(e.lead_frames, 10u);
    EXPECT_EQ(e.ticks, 30u) << e.file;  // 1 s of lead-in, 2 s of its own
    EXPECT_TRUE(e.discarded.empty()) << e.file;
    forks[e.fork_tick].push_back(e.branch);
  }
  ASSERT_NE(parent, nullptr);
  EXPECT_EQ(parent->ticks, 90u);
  const std::vector<std::string> names = {"brake", "keep", "left", "right", "sampled5"};
  ASSERT_EQ(forks.size(), 2u);
  for (auto& [tick, got] : forks) {
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, names) << "fork at " << tick;
  }
  EXPECT_EQ(forks.begin()->first, 30u);
  EXPECT_EQ(forks.rbegin()->first, 60u);
  EXPECT_EQ(collectBranchNames(6).back(), "sampled6");
  const VerifyResult v = verifyDataset(dataset());
  EXPECT_TRUE(v.ok()) << (v.bad.empty() ? "" : v.bad[0].first + ": " + v.bad[0].second);
  EXPECT_EQ(v.episodes, 11);
}

void theLeadInIsTheParentsThenTheBranchsActionsDrive() {
  const std::string dir = dataset();
  const std::string stem = (fs::path(dir) / "ep000000_Maple_ClearNoon").string();
  EpisodeReader parent(stem + ".h5");
  const size_t fork = 60, lead = 10;
  std::map<std::string, std::unique_ptr<EpisodeReader>> b;
  for (const char* n : {"brake", "keep", "left", "right", "sampled5"})
    b[n] = std::make_unique<EpisodeReader>(stem + "_f000060_" + n + ".h5");
  for (auto& [name, r] : b) {
    // Every dataset of the lead-in frames is the parent's, byte for byte.
    for (const char* field : {"/cameras/front/rgb", "/cameras/front/depth_mm", "/bev/label",
                              "/bev/flow", "/ego/pose", "/expert/action", "/route_map"})
      EXPECT_EQ(r->frames(field, 0, lead), parent.frames(field, fork - lead, lead))
          << name << " " << field;
  }
  // From the fork tick on, the car drives the branch's action; the expert's
  // is still recorded (what it would do from the branch's states).
  const std::vector<float> held = floats(parent, "/ego/applied_action", fork - 1);
  for (size_t f = lead; f < 30; ++f) {
    const auto brake = floats(*b["brake"], "/ego/applied_action", f);
    EXPECT_FLOAT_EQ(brake[0], -1.0f);
    EXPECT_FLOAT_EQ(brake[1], 0.0f);
    const auto keep = floats(*b["keep"], "/ego/applied_action", f);
    EXPECT_NEAR(keep[0], held[0], 1e-5);
    EXPECT_NEAR(keep[1], held[1], 1e-5);
    EXPECT_NEAR(floats(*b["left"], "/ego/applied_action", f)[1], std::max(-1.0f, held[1] - 0.5f),
                1e-5);
    EXPECT_NEAR(floats(*b["right"], "/ego/applied_action", f)[1], std::min(1.0f, held[1] + 0.5f),
                1e-5);
    // The recorded steering offset is the applied steering minus the expert's.
    const auto left = b["left"].get();
    EXPECT_NEAR(floats(*left, "/expert/steer_noise", f)[0],
                floats(*left, "/ego/applied_action", f)[1] - floats(*left, "/expert/action", f)[1],
                1e-5);
  }
  // Sampled actions change every half second (5 ticks) and are held between.
  std::vector<float> steer;
  for (size_t f = lead; f < 30; ++f)
    steer.push_back(floats(*b["sampled5"], "/ego/applied_action", f)[1]);
  EXPECT_EQ(steer[0], steer[4]);
  EXPECT_NE(steer[4], steer[5]);
  // The futures differ: the ego ends elsewhere in each branch.
  std::vector<std::vector<uint8_t>> ends;
  for (auto& [name, r] : b) ends.push_back(r->frame("/ego/pose", 29));
  for (size_t i = 0; i < ends.size(); ++i)
    for (size_t j = i + 1; j < ends.size(); ++j) EXPECT_NE(ends[i], ends[j]);
}

void statsAndSequencesReadThem() {
  const nlohmann::json st = datasetStats(dataset());
  ASSERT_TRUE(st.contains("branches"));
  EXPECT_EQ(st["branches"]["forks"], 2);
  EXPECT_EQ(st["branches"]["files"], 10);
  const Manifest m = readManifest(dataset());
  uint64_t usable = 0, starts = 0;
  for (const ManifestEpisode& e : m.episodes)
    if (e.role == "branch") {
      usable += e.usable_frames;
      // A window reads 4 frames at stride 2 and the action chosen from its last: 8 frames.
      for (const auto& [from, to] : e.usable) starts += to - from > 7 ? to - from - 7 : 0;
    }
  EXPECT_EQ(st["branches"]["frames"], usable);
  EXPECT_GE(usable, 290u);  // of 300: a collision's own frame goes
  // Braking for 2 s leaves the ego behind where its parent drove on to.
  EXPECT_GT(st["branches"]["per_branch"]["brake"]["end_apart_m"].get<double>(), 0.5);
  // Sequences draw windows from the branches as from any episode, and the
  // transition's action in a branch is the one it drove.
  SequenceSpec spec;
  spec.length = 4;
  spec.frequency_hz = 5;
  spec.height = 40;
  spec.width = 104;
  SequenceSampler sampler(m, spec, 1);
  size_t in_branches = 0;
  for (size_t i = 0; i < sampler.windows(); ++i)
    in_branches += m.episodes[sampler.next().episode].role == "branch";
  EXPECT_EQ(in_branches, starts);
  EXPECT_GE(starts, 200u);
  spec.model_arrays = false;
  spec.fields = {"ego/applied_action"};
  SequenceLoader loader(dataset(), spec, 50, 1, 1, 2);
  size_t checked = 0;
  for (size_t k = 0; k * 50 < loader.windows(); ++k) {
    const SequenceBatch batch = loader.next();
    const auto& f = batch.fields.at("ego/applied_action");
    for (int i = 0; i < batch.B; ++i) {
      const ManifestEpisode& e = m.episodes[batch.windows[static_cast<size_t>(i)].episode];
      if (e.branch != "brake" || batch.windows[static_cast<size_t>(i)].start < e.lead_frames)
        continue;
      for (int t = 0; t < batch.T; ++t) {
        float a[2];
        std::memcpy(a, &f.bytes[static_cast<size_t>((i * batch.T + t) * 8)], 8);
        EXPECT_FLOAT_EQ(a[0], -1.0f) << e.file << " window " << i << " step " << t;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 10u);
}

// One collection read three ways: rendering is most of a test's time (minutes
// under the sanitizers), and each test runs in a process of its own.
TEST(Branches, LinkedToTheirParentItsLeadInThenTheirActionsReadAsEpisodes) {
  {
    SCOPED_TRACE("the manifest and verify");
    eachForkGivesItsBranchesLinkedToTheirParent();
  }
  {
    SCOPED_TRACE("the frames");
    theLeadInIsTheParentsThenTheBranchsActionsDrive();
  }
  {
    SCOPED_TRACE("stats and Sequences");
    statsAndSequencesReadThem();
  }
}

TEST(Branches, ARerunKeepsThemAndAnEpisodeCollectedAgainGetsNewOnes) {
  const Dir dir("dt_branches_rerun_");
  CollectOptions o = options(dir.path);
  o.max_ticks = 50;  // one fork, at 3 s
  o.branches = 2;
  const CollectResult first = collect(o);
  EXPECT_EQ(first.branch_files, 2);
  EXPECT_EQ(first.files, 3);
  const CollectResult again = collect(o);
  EXPECT_EQ(again.skipped, 1);
  EXPECT_EQ(again.files, 0);
  // A stale branch of an unfinished try (its parent gone) is replaced.
  const fs::path parent = fs::path(dir.path) / "ep000000_Maple_ClearNoon.h5";
  const fs::path brake = fs::path(dir.path) / "ep000000_Maple_ClearNoon_f000030_brake.h5";
  fs::remove(parent);
  fs::resize_file(brake, 100);
  const CollectResult redo = collect(o);
  EXPECT_EQ(redo.branch_files, 2);
  const VerifyResult v = verifyDataset(dir.path);
  EXPECT_TRUE(v.ok()) << (v.bad.empty() ? "" : v.bad[0].first + ": " + v.bad[0].second);
  EXPECT_EQ(v.episodes, 3);
  // A branch listed at another fork tick than it was made at is caught by
  // its lead-in, which is no longer its parent's frames there.
  const fs::path manifest = fs::path(dir.path) / "manifest.json";
  nlohmann::json j;
  std::ifstream(manifest) >> j;
  for (auto& e : j["episodes"])
    if (e.value("branch", "") == "brake") e["fork_tick"] = 35;
  std::ofstream(manifest) << j.dump();
  const VerifyResult moved = verifyDataset(dir.path);
  ASSERT_EQ(moved.bad.size(), 1u);
  EXPECT_NE(moved.bad[0].second.find("differ from its parent's frames 25-34"), std::string::npos)
      << moved.bad[0].second;
  // Another setting is another dataset; a learner cannot be forked.
  o.branches = 3;
  EXPECT_THROW(collect(o), InputError);
  CollectOptions bad = options(dir.path + "_x");
  bad.branch_every_s = 0.5;  // shorter than the lead-in
  EXPECT_THROW(collect(bad), InputError);
  bad = options(dir.path + "_x");
  bad.learner = "mile:x.pt";
  bad.make_learner = [](const TownPtr&, const Route&) { return std::unique_ptr<Agent>(); };
  EXPECT_THROW(collect(bad), InputError);
  fs::remove_all(dir.path + "_x");
}

TEST(Branches, ABranchKeepsTheFramesOfLeavingTheRoute) {
  CleaningRule rule;
  rule.discard_deviation = false;
  rule.min_usable_s = 0;
  EXPECT_TRUE(cleanEpisode(30, 10.0, {}, "route deviation", rule).discarded.empty());
  EXPECT_EQ(cleanEpisode(30, 10.0, {}, "route deviation").discarded, "route deviation");
}

}  // namespace
}  // namespace dt
