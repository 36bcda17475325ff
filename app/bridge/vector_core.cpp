#include "app/bridge/vector_core.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include "world/util/input_error.h"

namespace dt::py {

VectorCore::VectorCore(const EnvConfig& cfg, int n, int workers) {
  if (n < 1 || n > 256)
    throw InputError("num_envs: give 1 to 256 environments, got " + std::to_string(n));
  if (cfg.agents != 1) throw InputError("VectorEnv: one car per environment");
  if (workers < 0) throw InputError("threads: give >= 1, or None for one per core");
  if (workers == 0) workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  workers = std::min(workers, n);
  for (int i = 0; i < n; ++i) envs_.push_back(std::make_unique<EnvCore>(cfg));
  errors_.resize(static_cast<size_t>(n));
  fields_ = envs_.front()->observationFields();
  workers_ = workers;  // before the threads, which read it
  // Worker 0 is the calling thread: it runs its share instead of waiting.
  for (int w = 1; w < workers; ++w) threads_.emplace_back([this, w] { work(w); });
}

VectorCore::~VectorCore() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : threads_) t.join();
  // The environments go after the workers whose threads held their renderers.
}

namespace {

const Field* fieldNamed(const EnvCore& env, const std::string& name) {
  for (const auto* list : {&env.observation(), &env.constants()})
    for (const Field& f : *list)
      if (f.name == name) return &f;
  return nullptr;
}

}  // namespace

void VectorCore::runShare(int w) {
  const int n = size();
  for (int i = w; i < n; i += workers_) {
    const VectorOp& op = (*ops_)[static_cast<size_t>(i)];
    EnvCore& env = *envs_[static_cast<size_t>(i)];
    try {
      if (op.kind == VectorOp::Reset) env.reset(op.route_seed, op.repetition);
      if (op.kind == VectorOp::Step) env.step(op.control);
      for (const StackTarget& t : *into_) {
        uint8_t* to = t.data + static_cast<size_t>(i) * t.bytes;
        if (t.name == kPreviousFlow) {
          const std::vector<float>& flow = env.info().previous_flow;
          if (flow.size() * sizeof(float) == t.bytes)
            std::memcpy(to, flow.data(), t.bytes);
          else
            std::memset(to, 0, t.bytes);
          continue;
        }
        const Field* f = fieldNamed(env, t.name);
        if (!f || f->bytes.size() != t.bytes)
          throw std::logic_error("VectorEnv: environment " + std::to_string(i) + "'s " + t.name +
                                 (f ? " differs in size from its space" : " is missing"));
        std::memcpy(to, f->bytes.data(), t.bytes);
      }
    } catch (...) {
      errors_[static_cast<size_t>(i)] = std::current_exception();
    }
  }
}

namespace {

// A batch of light environments takes about a millisecond: a thread that
// sleeps between batches would lose a good share of it to being woken. Each
// waits spinning this long first, then sleeps (a spinning thread holds its
// core: only as long as a batch's work).
constexpr auto kSpin = std::chrono::microseconds(500);

// The CPU's hint that this is a wait loop: it yields the core's resources to
// a thread sharing it (SMT, or a VM's cores on one physical core).
inline void pause() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

template <class Ready>
bool spinFor(Ready ready) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (;;) {
    for (int k = 0; k < 64; ++k) {
      if (ready()) return true;
      pause();
    }
    if (std::chrono::steady_clock::now() > until) return ready();
  }
}

}  // namespace

void VectorCore::work(int w) {
  uint64_t seen = 0;
  for (;;) {
    auto started = [&] { return stop_.load() || generation_.load() != seen; };
    if (!spinFor(started)) {
      std::unique_lock<std::mutex> lock(mu_);
      start_.wait(lock, started);
    }
    if (stop_) return;
    seen = generation_;
    runShare(w);
    if (pending_.fetch_sub(1) == 1) {
      std::lock_guard<std::mutex> lock(mu_);
      finished_.notify_one();
    }
  }
}

void VectorCore::run(const std::vector<VectorOp>& ops, const std::vector<StackTarget>& into) {
  if (ops.size() != envs_.size())
    throw std::invalid_argument("VectorCore::run: one op per environment expected");
  std::fill(errors_.begin(), errors_.end(), nullptr);
  ops_ = &ops;
  into_ = &into;
  pending_ = workers_ - 1;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++generation_;
  }
  start_.notify_all();
  runShare(0);
  auto finished = [&] { return pending_.load() == 0; };
  if (!spinFor(finished)) {
    std::unique_lock<std::mutex> lock(mu_);
    finished_.wait(lock, finished);
  }
  ops_ = nullptr;
  into_ = nullptr;
  for (const std::exception_ptr& e : errors_)
    if (e) std::rethrow_exception(e);
}

}  // namespace dt::py
