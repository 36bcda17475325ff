#include "world/command.h"

namespace dt {

const char* commandName(Command c) {
  switch (c) {
    case Command::FollowLane:
      return "follow_lane";
    case Command::Left:
      return "left";
    case Command::Right:
      return "right";
    case Command::Straight:
      return "straight";
    case Command::ChangeLaneLeft:
      return "change_lane_left";
    case Command::ChangeLaneRight:
      return "change_lane_right";
  }
  return "?";
}

}  // namespace dt
