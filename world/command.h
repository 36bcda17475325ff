// The high-level command of a route step (CARLA's RoadOption): what the route
// planner hands a driver, and what an episode file records each frame.
#pragma once

#include <cstdint>

namespace dt {

enum class Command : uint8_t { FollowLane, Left, Right, Straight, ChangeLaneLeft, ChangeLaneRight };
constexpr int kCommands = 6;
const char* commandName(Command c);

}  // namespace dt
