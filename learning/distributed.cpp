#include "learning/distributed.h"

// Gloo's process group is compiled into Debian's libtorch, but its header is
// guarded by the definition USE_C10D_GLOO, which Debian's Torch config does not pass.
#ifndef USE_C10D_GLOO
#define USE_C10D_GLOO
#endif
#include <cstdlib>
#include <stdexcept>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "learning/distributed_impl.h"
#include "world/util/input_error.h"

namespace dt::mile {

namespace {

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

int envInt(const char* name, int lo, int hi) {
  const char* v = env(name);
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || x < lo || x > hi)
    throw InputError(std::string("environment variable ") + name + "=" + v +
                     ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "]");
  return static_cast<int>(x);
}

bool loopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

// y = sum over ranks of x; dL/dx = sum over ranks of dL/dy (every rank's loss
// depends on every rank's x through y).
struct AllReduceSum : torch::autograd::Function<AllReduceSum> {
  static c10d::ProcessGroupGloo*& group() {
    static c10d::ProcessGroupGloo* pg = nullptr;
    return pg;
  }
  static torch::Tensor sum(const torch::Tensor& x) {
    std::vector<torch::Tensor> io{x.detach().clone().contiguous()};
    group()->allreduce(io)->wait();
    return io[0];
  }
  static torch::Tensor forward(torch::autograd::AutogradContext*, const torch::Tensor& x) {
    return sum(x);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext*,
                                                 torch::autograd::variable_list grad) {
    return {sum(grad[0])};
  }
};

struct GlooImpl : DataParallel::Impl {
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;

  void averageGradients(const std::vector<torch::Tensor>& params, size_t bucket_bytes) override {
    const int n = pg->getSize();
    std::vector<torch::Tensor> grads;
    for (const torch::Tensor& p : params) {
      torch::Tensor& g = p.mutable_grad();
      if (!g.defined()) g = torch::zeros_like(p);
      grads.push_back(g);
    }
    struct Bucket {
      std::vector<size_t> members;
      torch::Tensor flat;
      c10::intrusive_ptr<c10d::Work> work;
    };
    std::vector<Bucket> buckets;
    size_t bytes = bucket_bytes;
    for (size_t i = 0; i < grads.size(); ++i) {
      if (bytes >= bucket_bytes) {
        buckets.emplace_back();
        bytes = 0;
      }
      buckets.back().members.push_back(i);
      bytes += grads[i].numel() * grads[i].element_size();
    }
    for (Bucket& b : buckets) {  // pack one, send it, pack the next while it is in flight
      std::vector<torch::Tensor> parts;
      for (size_t i : b.members) parts.push_back(grads[i].reshape({-1}));
      b.flat = torch::cat(parts);
      std::vector<torch::Tensor> io{b.flat};
      b.work = pg->allreduce(io);
    }
    for (Bucket& b : buckets) {
      b.work->wait();
      b.flat.div_(n);
      int64_t offset = 0;
      for (size_t i : b.members) {
        const int64_t k = grads[i].numel();
        grads[i].copy_(b.flat.slice(0, offset, offset + k).view_as(grads[i]));
        offset += k;
      }
    }
  }

  void average(torch::Tensor& t) override {
    std::vector<torch::Tensor> io{t};
    pg->allreduce(io)->wait();
    t.div_(pg->getSize());
  }

  void broadcast(std::vector<torch::Tensor> tensors) override {
    torch::NoGradGuard ng;
    for (torch::Tensor& t : tensors) {
      std::vector<torch::Tensor> io{t.is_contiguous() ? t : t.contiguous()};
      pg->broadcast(io)->wait();
      if (!t.is_contiguous()) t.copy_(io[0]);
    }
  }

  void barrier() override { pg->barrier()->wait(); }

  torch::Tensor sumAcrossRanks(const torch::Tensor& t) override {
    AllReduceSum::group() = pg.get();
    return AllReduceSum::apply(t);
  }
};

}  // namespace

WorldInfo worldFromEnv() {
  WorldInfo w;
  const bool torchrun = env("WORLD_SIZE") || env("RANK");
  if (torchrun) {
    if (!env("WORLD_SIZE") || !env("RANK"))
      throw InputError("set both RANK and WORLD_SIZE (or neither) for data-parallel training");
    w.size = envInt("WORLD_SIZE", 1, 65536);
    w.rank = envInt("RANK", 0, w.size - 1);
    w.source = "env";
  } else if (env("OMPI_COMM_WORLD_SIZE")) {
    w.size = envInt("OMPI_COMM_WORLD_SIZE", 1, 65536);
    w.rank = envInt("OMPI_COMM_WORLD_RANK", 0, w.size - 1);
    w.source = "mpirun";
  } else if (env("PMI_SIZE")) {
    w.size = envInt("PMI_SIZE", 1, 65536);
    w.rank = envInt("PMI_RANK", 0, w.size - 1);
    w.source = "mpirun";
  } else {
    return w;
  }
  if (const char* a = env("MASTER_ADDR")) w.master_addr = a;
  if (env("MASTER_PORT")) w.master_port = envInt("MASTER_PORT", 1, 65535);
  return w;
}

DataParallel::DataParallel(const WorldInfo& w, std::chrono::milliseconds timeout) : world_(w) {
  auto impl = std::make_unique<GlooImpl>();
  c10d::TCPStoreOptions so;
  so.port = static_cast<uint16_t>(w.master_port);
  so.isServer = w.rank == 0;
  so.numWorkers = static_cast<size_t>(w.size);
  so.waitWorkers = true;
  so.timeout = timeout;
  const std::string where = w.master_addr + ":" + std::to_string(w.master_port);
  try {
    auto store = c10::make_intrusive<c10d::TCPStore>(w.master_addr, so);
    auto opts = c10d::ProcessGroupGloo::Options::create();
    opts->timeout = timeout;
    // GLOO_SOCKET_IFNAME picks the interface across nodes; on one node, loopback.
    if (const char* ifname = env("GLOO_SOCKET_IFNAME"))
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    else if (loopback(w.master_addr))
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    impl->pg = c10::make_intrusive<c10d::ProcessGroupGloo>(store, w.rank, w.size, opts);
  } catch (const std::exception& e) {
    throw std::runtime_error("data-parallel rendezvous at " + where + " (rank " +
                             std::to_string(w.rank) + " of " + std::to_string(w.size) +
                             ") failed: " + std::string(e.what()).substr(0, 300));
  }
  impl_ = std::move(impl);
}

DataParallel::~DataParallel() = default;

}  // namespace dt::mile
