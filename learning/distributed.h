// Data-parallel training over torch's c10d Gloo backend (CPU; Debian's libtorch
// has Gloo but neither MPI nor NCCL, and no C++ DistributedDataParallel).
// One process per rank; each trains on its own share of every global batch
// and the gradients are averaged with bucketed allreduces before the
// optimiser step, so every rank keeps identical weights (docs/training.md).
// Torch-free header: the trainer and the CLI read the rank from it.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace dt::mile {

// Where this process stands in the job: from RANK, WORLD_SIZE, MASTER_ADDR and
// MASTER_PORT (torchrun's variables), or, under mpirun, OMPI_COMM_WORLD_RANK /
// OMPI_COMM_WORLD_SIZE (or PMI_RANK / PMI_SIZE) with MASTER_ADDR defaulting to
// 127.0.0.1 and MASTER_PORT to 29500. None of them: one rank. Throws
// InputError naming the variable when one is malformed or inconsistent.
struct WorldInfo {
  int rank = 0, size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::string source = "none";  // "env", "mpirun" or "none"
};
WorldInfo worldFromEnv();

class DataParallel {
 public:
  // Connects every rank (rank 0 hosts the TCP store); waits up to `timeout`
  // for the others, then throws naming the address.
  explicit DataParallel(const WorldInfo& w,
                        std::chrono::milliseconds timeout = std::chrono::minutes(5));
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;
  int rank() const { return world_.rank; }
  int size() const { return world_.size; }
  struct Impl;  // torch's types, in distributed.cpp and the trainer

  Impl& impl() { return *impl_; }

 private:
  WorldInfo world_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dt::mile
