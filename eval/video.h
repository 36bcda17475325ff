// `eval --video`: one MP4 per episode (OpenCV's VideoWriter, MPEG-4 part 2,
// at the World's tick rate). Each frame: the ego's front camera; the ground
// truth BEV; what the agent believes (a learned agent's decoded BEV, marked
// when imagined) beside it; the route map; time, speed and the applied
// control. Written as NAME.partial.mp4 and renamed when the episode ends.
#pragma once

#include <memory>
#include <string>

#include "agents/episode.h"
#include "planners/route.h"
#include "world/town.h"

namespace dt {

class VideoSink : public EpisodeSink {
 public:
  VideoSink(const std::string& path, const TownPtr& town, const Route& route, Agent& agent);
  ~VideoSink() override;
  void tick(const World& world, int ego, const VehicleControl& applied) override;
  void end(const World& world, int ego) override;
  uint64_t frames() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dt
