// The C++ half of `dreamtown.VectorEnv`: N independent EnvCores stepped at
// once on worker threads, each observation field copied by the workers into
// one (N, ...) array. Environment i always runs on worker i % workers (worker 0
// is the calling thread), and each thread renders on its own EGL context
// (sharedRenderer): the same pixels as one EnvCore on one thread, with no
// lock around the renderer.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "app/bridge/env_core.h"

namespace dt::py {

// What one environment does in a batch.
struct VectorOp {
  enum Kind { Skip, Reset, Step } kind = Skip;
  uint64_t route_seed = 0;  // Reset
  int repetition = 0;       // Reset
  VehicleControl control;   // Step
};

// Where run() puts one observation field of every environment: N x `bytes`
// at `data` (environment i's at data + i * bytes), filled by the worker that
// ran environment i.
// The target name of StepInfo::previous_flow (info["previous_bev_flow"]):
// zeros for an environment that has none (just reset).
inline const char* const kPreviousFlow = "info/previous_bev_flow";

struct StackTarget {
  std::string name;  // "cameras/front/rgb", or kPreviousFlow
  uint8_t* data = nullptr;
  size_t bytes = 0;  // one environment's
};

class VectorCore {
 public:
  // `workers` threads, the caller's included (at most n; 0: as many as the
  // machine has cores).
  // Throws InputError for a bad config, as EnvCore does.
  VectorCore(const EnvConfig& cfg, int n, int workers);
  ~VectorCore();
  VectorCore(const VectorCore&) = delete;
  VectorCore& operator=(const VectorCore&) = delete;

  int size() const { return static_cast<int>(envs_.size()); }
  int workers() const { return workers_; }
  EnvCore& env(int i) { return *envs_.at(static_cast<size_t>(i)); }
  const EnvCore& env(int i) const { return *envs_.at(static_cast<size_t>(i)); }

  // Runs ops[i] on environment i, all at once, then copies each one's
  // observation fields named in `into` (the camera constants among them)
  // into place; returns when every one is done. An exception in any is
  // rethrown here (the lowest index's) after all have finished.
  void run(const std::vector<VectorOp>& ops, const std::vector<StackTarget>& into = {});
  // Each environment's observation fields, the camera constants among them
  // (EnvCore::observationFields, the same for all): those that do not vary
  // in rows are what `into` may name.
  const std::vector<FieldSpec>& fields() const { return fields_; }

 private:
  void runShare(int w);  // worker w's environments: w, w + workers, ...
  void work(int w);
  std::vector<std::unique_ptr<EnvCore>> envs_;
  std::vector<std::thread> threads_;
  int workers_ = 0;
  std::vector<FieldSpec> fields_;
  // The batch in hand: workers wait (spinning, then asleep) for
  // `generation_` to change, run their environments' ops and count down
  // `pending_`; the caller runs worker 0's and waits for the count to reach 0.
  std::mutex mu_;
  std::condition_variable start_, finished_;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  const std::vector<VectorOp>* ops_ = nullptr;
  const std::vector<StackTarget>* into_ = nullptr;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace dt::py
