// Semantic classes of the cameras, numbered and coloured as CARLA 0.9's
// palette (CityScapes colours) so tools written for CARLA read our images.
#pragma once

#include <array>
#include <cstdint>

namespace dt {

enum class SemanticClass : uint8_t {
  Unlabeled = 0,
  Building = 1,
  Pedestrian = 4,
  Pole = 5,
  RoadLine = 6,
  Road = 7,
  Sidewalk = 8,
  Vegetation = 9,
  Vehicle = 10,
  TrafficSign = 12,
  Sky = 13,
  TrafficLight = 18,
  Terrain = 22,
};

constexpr int kSemanticClasses = 23;

// RGB colour of each class id (unused ids black).
inline const std::array<std::array<uint8_t, 3>, kSemanticClasses>& semanticPalette() {
  static const std::array<std::array<uint8_t, 3>, kSemanticClasses> p = [] {
    std::array<std::array<uint8_t, 3>, kSemanticClasses> q{};
    q[0] = {0, 0, 0};
    q[1] = {70, 70, 70};
    q[2] = {100, 40, 40};
    q[3] = {55, 90, 80};
    q[4] = {220, 20, 60};
    q[5] = {153, 153, 153};
    q[6] = {157, 234, 50};
    q[7] = {128, 64, 128};
    q[8] = {244, 35, 232};
    q[9] = {107, 142, 35};
    q[10] = {0, 0, 142};
    q[11] = {102, 102, 156};
    q[12] = {220, 220, 0};
    q[13] = {70, 130, 180};
    q[14] = {81, 0, 81};
    q[18] = {250, 170, 30};
    q[22] = {145, 170, 100};
    return q;
  }();
  return p;
}

}  // namespace dt
