#include "app/mpi.h"

#include <mpi.h>

#include <cstdlib>

namespace dt::app {

namespace {

bool launchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

}  // namespace

MpiSession::MpiSession() {
  if (!launchedByMpi()) return;
  MPI_Init(nullptr, nullptr);
  active_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() {
  if (active_) MPI_Finalize();
}

int MpiSession::maxOverRanks(int v) const {
  if (!active_) return v;
  int out = v;
  MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

std::vector<std::string> MpiSession::gather(const std::string& text) const {
  if (!active_) return {text};
  int n = static_cast<int>(text.size());
  std::vector<int> sizes(static_cast<size_t>(size_)), at(static_cast<size_t>(size_), 0);
  MPI_Gather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank_ == 0) {
    for (int r = 1; r < size_; ++r) at[r] = at[r - 1] + sizes[r - 1];
    all.resize(static_cast<size_t>(at.back() + sizes.back()));
  }
  MPI_Gatherv(text.data(), n, MPI_CHAR, all.data(), sizes.data(), at.data(), MPI_CHAR, 0,
              MPI_COMM_WORLD);
  std::vector<std::string> out;
  if (rank_ == 0)
    for (int r = 0; r < size_; ++r) out.push_back(all.substr(at[r], sizes[r]));
  return out;
}

}  // namespace dt::app
