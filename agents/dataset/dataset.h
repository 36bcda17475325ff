// The expert dataset on disk, after collection: the cleaning rule applied to
// each episode, the manifest (DIR/manifest.json) as a struct the trainer reads,
// and the two checks users run on a dataset: `dataset verify` (every file whole,
// as the manifest says, with the schema's datasets and no NaN) and
// `dataset stats` (what the dataset contains, as JSON and PNG charts).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "agents/dataset/route_log.h"
#include "world/util/chart.h"

namespace dt {

// Roach's cleaning, stated at 25 Hz in frames, kept in seconds so it means the
// same at any tick rate (docs/datasets.md): frames from `before_violation_s`
// before a rule violation (a collision, a red light or stop sign run) up to
// `after_violation_s` after it are unusable; so are the last `blocked_s` of an
// episode that ended blocked or timed out; an episode that deviated from its
// route, or has fewer than `min_usable_s` of usable frames left, is discarded.
struct CleaningRule {
  double before_violation_s = 12.0;  // Roach: 300 frames at 25 Hz
  double after_violation_s = 2.0;    // the crash itself and the recoil
  double blocked_s = 24.0;           // Roach: 600 frames at 25 Hz
  double min_usable_s = 12.0;        // Roach: 300 frames at 25 Hz
  // A deviation discards the episode (its expert no longer drives the
  // route); a branch of `collect --branches` keeps its frames, whose future
  // is what its actions made.
  bool discard_deviation = true;
};

struct DroppedSpan {
  uint64_t from = 0, to = 0;  // frames [from, to)
  std::string reason;         // the infraction type
};

struct Cleaning {
  std::vector<uint8_t> usable;  // one per frame, 1 = train on it
  std::vector<DroppedSpan> dropped;
  std::string discarded;  // empty when the episode is kept
  uint64_t usableFrames() const;
  // Maximal runs of usable frames as [from, to) (none when discarded).
  std::vector<std::pair<uint64_t, uint64_t>> spans() const;
};

// Frame i is the state after tick i + 1, at t = (i + 1) / hz seconds.
Cleaning cleanEpisode(uint64_t frames, double hz, const std::vector<Infraction>& infractions,
                      const std::string& end_reason, const CleaningRule& rule = {});

struct ManifestEpisode {
  std::string file, town, weather, rig, planner, sha256, discarded;
  std::string role;  // "ego", "traffic" (--all-agents) or "branch" (--branches)
  int vehicle = 0;
  // A branch (collect --branches): its parent episode's file, the parent's
  // frame its actions first change (frames [fork_tick - lead_frames,
  // fork_tick) of the parent are its first lead_frames frames), its name.
  std::string parent, branch;
  uint64_t fork_tick = 0, lead_frames = 0;
  // A branch's frame i is the moment of its parent's frame parentFrame(i).
  uint64_t parentFrame(uint64_t i) const { return fork_tick - lead_frames + i; }
  uint64_t seed = 0, ticks = 0, usable_frames = 0;
  int episode = 0;
  double hz = 0;
  std::vector<std::pair<uint64_t, uint64_t>> usable;  // [from, to) frame spans
};

struct Manifest {
  int version = 0;
  std::vector<ManifestEpisode> episodes;
  uint64_t frames = 0;  // usable frames over all kept episodes
  nlohmann::json settings;
};

// DIR/manifest.json; throws InputError naming the file and what is wrong.
Manifest readManifest(const std::string& dir);
// One dataset or several: "DIR" or "DIR1,DIR2,...". With several (e.g. an
// expert dataset and a DAgger one, `collect --learner`), the episodes are
// concatenated in that order with each file as the absolute DIR/file, the
// frames summed and the settings a list.
Manifest readManifests(const std::string& dirs);
// The renderer versions (world/render/version.h) of a manifest's images, each
// once, in order; a dataset collected before they were recorded counts as 1.
std::vector<int> rendererVersions(const Manifest& m);
// The directories of such a spec, in order (a directory whose own name holds
// a comma is one directory).
std::vector<std::string> datasetDirs(const std::string& dirs);
// The manifest entry of one whole episode file, read back from the file.
nlohmann::json manifestEntry(const std::string& dir, const std::string& file, int episode);

// What `verify` finds wrong with one episode file against its manifest
// entry (its hash, schema, shapes, every chunk's checksum, NaNs); empty when
// it is whole.
std::string checkEpisode(const std::string& path, const ManifestEpisode& m);

struct VerifyResult {
  int episodes = 0;
  uint64_t frames = 0;
  std::vector<std::pair<std::string, std::string>> bad;  // file, reason
  bool ok() const { return bad.empty(); }
};
// Opens every episode of the manifest and checks it (hash, schema version,
// datasets and shapes, frame counts, finite values); an .h5 file in DIR that
// the manifest does not list is bad too.
VerifyResult verifyDataset(const std::string& dir);

// Usable frames per town and weather, BEV class frequencies, histograms of
// speed, steering, acceleration and commands.
nlohmann::json datasetStats(const std::string& dir);

// The chart of datasetStats' JSON (STEM.png and STEM.svg): a panel each.
Chart datasetStatsChart(const nlohmann::json& stats, const std::string& stem);

// Lower-case hex SHA-256 of a file (the manifest's hash of each episode).
std::string sha256File(const std::string& path);

}  // namespace dt
