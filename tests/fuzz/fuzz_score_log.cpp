// `score --log FILE [--summary]` and `compare`: any bytes as an
// episodes.jsonl either score or throw InputError naming the file, line and
// field (exit 2).
#include <cstdint>
#include <string>

#include "eval/compare.h"
#include "eval/evaluate.h"
#include "eval/leaderboard.h"
#include "world/util/input_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)dt::summarise(dt::parseRouteLog(text, "log"));
  } catch (const dt::InputError&) {
  }
  try {
    int repetitions = 1;
    const auto merged = dt::mergeEpisodes(dt::episodesFromJsonl(text, "log"), &repetitions);
    if (!merged.empty())
      (void)dt::evalSummary(merged.front().suite, merged, dt::summariseAgents(merged, repetitions),
                            repetitions, nullptr);
  } catch (const dt::InputError&) {
  }
  try {
    const auto eps = dt::parseEpisodes(text, "log");
    (void)dt::comparisonJson(dt::compareEpisodes(eps, eps));
  } catch (const dt::InputError&) {
  }
  return 0;
}
