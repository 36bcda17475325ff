// MPI for `mpirun -np K dreamtown collect|eval ...`: the ranks split the
// episode list; rank 0 writes collect's merged manifest, or eval's files and
// summary from every rank's episodes, once every rank is done. MPI is
// started only when a launcher set the process up (OpenMPI's or PMI's
// environment), so a plain run never touches it.
#pragma once

#include <string>
#include <vector>

namespace dt::app {

class MpiSession {
 public:
  MpiSession();  // MPI_Init when launched by mpirun / srun, else a single rank
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  bool active() const { return active_; }
  // The largest of every rank's value (a barrier too); `v` on a single rank.
  int maxOverRanks(int v) const;
  // Every rank's `text` on rank 0, in rank order; empty on the others.
  std::vector<std::string> gather(const std::string& text) const;

 private:
  bool active_ = false;
  int rank_ = 0, size_ = 1;
};

}  // namespace dt::app
