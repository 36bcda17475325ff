// MilePolicy: a trained MILE checkpoint driving closed loop on its own sensors
// only — the rig it was trained with (rendered from the World as a camera
// would see it), the route map and its speed; no privileged state. It runs at
// the model's rate (every second tick of a 10 Hz World at 5 Hz) and holds its
// control in between. Modes (CLI.md): `recurrent` keeps the RSSM state for the
// whole episode; `reset` recomputes it from the last T observations each
// step. `imagine=R` drives the last R of every 2-second window in
// imagination (prior and own actions, no observation). Torch-free header.
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"
#include "planners/route.h"
#include "world/town.h"

namespace dt {

struct MileSpec {
  std::string spec;        // as given: "mile:RUN/checkpoints/last.pt?mode=reset"
  std::string checkpoint;  // RUN/checkpoints/last.pt
  std::string mode = "recurrent";
  double imagine = 0;  // share of each 2 s window driven without observing, in [0, 0.6]
};

// "mile:PATH[?mode=recurrent|reset][&imagine=R]". Throws InputError naming
// the spec, the key or the file, and the valid choices; checks that the run
// directory holds config.yaml and dataset.json beside checkpoints/.
MileSpec parseMileSpec(const std::string& spec);

// The model loaded once (CPU, eval mode) with its own EGL context and one
// renderer per town: one MileDriver drives many episodes, one at a time.
class MileDriver {
 public:
  explicit MileDriver(const MileSpec& spec);
  ~MileDriver();
  MileDriver(const MileDriver&) = delete;
  MileDriver& operator=(const MileDriver&) = delete;
  // A fresh agent (state reset) for one episode on `route` in `town`.
  std::unique_ptr<Agent> agent(const TownPtr& town, const Route& route);
  const MileSpec& spec() const;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dt
