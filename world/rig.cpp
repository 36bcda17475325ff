#include "world/rig.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "world/geometry.h"
#include "world/util/input_error.h"
#include "world/util/yaml_keys.h"

namespace dt {

double CameraSpec::focal() const { return sensor_width / (2.0 * std::tan(hfov_deg * kPi / 360.0)); }

Eigen::Matrix3d CameraSpec::intrinsics() const {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = K(1, 1) = focal();
  K(0, 2) = sensor_width / 2.0 - crop_left;
  K(1, 2) = sensor_height / 2.0 - crop_top;
  return K;
}

Eigen::Matrix4d CameraSpec::extrinsics() const {
  // OpenCV camera axes in a forward-looking ISO body frame.
  Eigen::Matrix3d cv_to_body;
  cv_to_body << 0, 0, 1,  //
      -1, 0, 0,           //
      0, -1, 0;
  const Eigen::Matrix3d mount = (Eigen::AngleAxisd(yaw_deg * kPi / 180, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(pitch_deg * kPi / 180, Eigen::Vector3d::UnitY()))
                                    .toRotationMatrix();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = mount * cv_to_body;
  T.block<3, 1>(0, 3) = Eigen::Vector3d(x, y, z);
  return T;
}

bool CameraSpec::wants(const std::string& o) const {
  for (const auto& x : outputs)
    if (x == o) return true;
  return false;
}

namespace {

CameraSpec camera(const std::string& name, double x, double y, double z, double yaw, double pitch,
                  double fov, int w, int h) {
  CameraSpec c;
  c.name = name;
  c.x = x;
  c.y = y;
  c.z = z;
  c.yaw_deg = yaw;
  c.pitch_deg = pitch;
  c.hfov_deg = fov;
  c.sensor_width = c.width = w;
  c.sensor_height = c.height = h;
  return c;
}

}  // namespace

const std::vector<Rig>& builtinRigs() {
  static const std::vector<Rig> rigs = [] {
    std::vector<Rig> r;
    // MILE: 100 deg, 1.5 m behind the centre and 2 m up; 960x600 cropped to
    // 832x320 (left 64, top 138) to drop the sky and the bonnet.
    CameraSpec f = camera("front", -1.5, 0, 2.0, 0, 0, 100, 960, 600);
    f.crop_left = 64;
    f.crop_top = 138;
    f.width = 832;
    f.height = 320;
    r.push_back({"front", "MILE's front camera: 100 deg, 960x600 cropped to 832x320", {f}});
    // Six 70 deg cameras every 60 deg round the roof: 10 deg overlaps, 360 deg.
    Rig s{"surround6", "six 70 deg cameras round the roof (nuScenes style), 480x224 each", {}};
    const char* names[] = {"front", "front_left", "back_left", "back", "back_right", "front_right"};
    for (int i = 0; i < 6; ++i) {
      const double yaw = 60.0 * i;
      const double a = yaw * kPi / 180;
      s.cameras.push_back(camera(names[i], 0.9 * std::cos(a), 0.5 * std::sin(a), 1.7,
                                 yaw > 180 ? yaw - 360 : yaw, 0, 70, 480, 224));
    }
    r.push_back(s);
    return r;
  }();
  return rigs;
}

std::string validRigNames() {
  std::string s;
  for (const auto& r : builtinRigs()) s += (s.empty() ? "" : ", ") + r.name;
  return s + ", or a rig YAML file";
}

Rig loadRig(const std::string& spec) {
  for (const auto& r : builtinRigs())
    if (r.name == spec) return r;
  if (!std::filesystem::exists(spec))
    throw InputError("unknown rig '" + spec + "'; valid: " + validRigNames());
  if (std::filesystem::is_directory(spec))
    throw InputError("rig " + spec + ": is a folder; valid: " + validRigNames());
  Rig rig;
  try {
    YAML::Node root = YAML::LoadFile(spec);
    checkYamlKeys(root, {"name", "description", "cameras"}, "rig file " + spec);
    rig.name =
        root["name"] ? root["name"].as<std::string>() : std::filesystem::path(spec).stem().string();
    rig.description =
        root["description"] ? root["description"].as<std::string>() : "rig from " + spec;
    if (!root["cameras"] || !root["cameras"].IsSequence() || root["cameras"].size() == 0)
      throw InputError("rig file " + spec + ": needs a non-empty 'cameras' list");
    for (const auto& n : root["cameras"]) {
      checkYamlKeys(n, {"name", "position", "yaw", "pitch", "fov", "width", "height", "outputs"},
                    "rig file " + spec + ": a camera");
      auto need = [&](const char* key) {
        if (!n[key]) throw InputError("rig file " + spec + ": a camera lacks '" + key + "'");
        return n[key];
      };
      CameraSpec c;
      c.name = need("name").as<std::string>();
      auto pos = need("position");
      if (!pos.IsSequence() || pos.size() != 3)
        throw InputError("rig file " + spec + ": camera " + c.name +
                         ": position must be [x, y, z]");
      c.x = pos[0].as<double>();
      c.y = pos[1].as<double>();
      c.z = pos[2].as<double>();
      c.yaw_deg = n["yaw"] ? n["yaw"].as<double>() : 0.0;
      c.pitch_deg = n["pitch"] ? n["pitch"].as<double>() : 0.0;
      c.hfov_deg = need("fov").as<double>();
      c.sensor_width = c.width = need("width").as<int>();
      c.sensor_height = c.height = need("height").as<int>();
      if (n["outputs"]) c.outputs = n["outputs"].as<std::vector<std::string>>();
      if (!(c.hfov_deg > 1 && c.hfov_deg < 179))
        throw InputError("rig file " + spec + ": camera " + c.name +
                         ": fov must be in (1, 179) degrees");
      if (c.width < 8 || c.height < 8 || c.width > 8192 || c.height > 8192)
        throw InputError("rig file " + spec + ": camera " + c.name +
                         ": width and height must be in [8, 8192]");
      for (const auto& o : c.outputs)
        if (o != "rgb" && o != "depth" && o != "semantic" && o != "instance")
          throw InputError("rig file " + spec + ": camera " + c.name + ": unknown output '" + o +
                           "'; valid: rgb, depth, semantic, instance");
      rig.cameras.push_back(c);
    }
  } catch (const YAML::Exception& e) {
    throw InputError("rig file " + spec + ": " + e.what());
  }
  return rig;
}

}  // namespace dt
