// What `dreamtown render` writes: per camera RGB, depth (16-bit PNG in mm,
// saturating at 65.535 m), semantic (CARLA palette), instance (16-bit PNG of
// actor id + 1); the BEV in colour, the route map, a contact sheet of all of
// it, and frame.json with every camera's intrinsics and extrinsics.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "world/bev.h"
#include "world/render/renderer.h"

namespace dt {

void writeCameraImages(const std::string& dir, const CameraImage& img);
nlohmann::json cameraJson(const CameraSpec& cam);
// One picture of a frame: every camera's RGB, semantic and depth, the BEV, its
// vehicle centre heatmap and the route map, each labelled.
void writeContactSheet(const std::string& path, const std::vector<CameraImage>& cams,
                       const BevFrame& bev, const std::string& title);
// Colours for a semantic image (RGB).
std::vector<uint8_t> semanticToRgb(const std::vector<uint8_t>& semantic);

}  // namespace dt
