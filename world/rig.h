// Camera rigs: where each camera sits on the ego vehicle, what it sees, and
// its exact pinhole model. Built in: `front` (MILE's camera) and `surround6`
// (six cameras round the roof, nuScenes style); others from a YAML file.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace dt {

struct CameraSpec {
  std::string name;
  // Mount in the ego frame (ISO 8855: x forward, y left, z up), metres / degrees.
  double x = 0, y = 0, z = 0;
  double yaw_deg = 0, pitch_deg = 0;        // yaw > 0 looks left, pitch > 0 looks down
  double hfov_deg = 90;                     // of the full sensor
  int sensor_width = 0, sensor_height = 0;  // before cropping
  int crop_left = 0, crop_top = 0;          // window of the sensor that is kept
  int width = 0, height = 0;                // output image
  std::vector<std::string> outputs{"rgb", "depth", "semantic", "instance"};

  double focal() const;  // pixels (square pixels)
  // Of the output (cropped) image; camera frame as OpenCV: x right, y down, z forward.
  Eigen::Matrix3d intrinsics() const;
  // Camera-to-ego 4x4 transform (camera frame as above).
  Eigen::Matrix4d extrinsics() const;
  bool wants(const std::string& output) const;
};

struct Rig {
  std::string name, description;
  std::vector<CameraSpec> cameras;
};

const std::vector<Rig>& builtinRigs();
// A built-in rig by name, or a YAML rig file (see docs/sensors.md). Throws
// InputError naming the valid rigs, or the file and field that is wrong.
Rig loadRig(const std::string& name_or_file);
std::string validRigNames();

}  // namespace dt
