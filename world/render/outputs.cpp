#include "world/render/outputs.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "world/render/semantic.h"
#include "world/util/io.h"

namespace dt {

namespace {

void writeMat(const std::string& path, const cv::Mat& m) {
  std::vector<uchar> buf;
  if (!cv::imencode(".png", m, buf)) throw std::runtime_error("could not encode " + path);
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

cv::Mat rgbMat(const std::vector<uint8_t>& rgb, int w, int h) {
  cv::Mat m(h, w, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// Depth for people: near bright, far dark, log scale to 100 m.
cv::Mat depthView(const CameraImage& img) {
  cv::Mat g(img.height, img.width, CV_8UC1);
  for (size_t i = 0; i < img.depth.size(); ++i) {
    const float d = std::clamp(img.depth[i], 0.5f, 100.0f);
    g.data[i] = static_cast<uint8_t>(255 * (1 - std::log(d / 0.5f) / std::log(200.0f)));
  }
  cv::Mat c;
  cv::applyColorMap(g, c, cv::COLORMAP_INFERNO);
  return c;
}

void label(cv::Mat& m, const std::string& text) {
  cv::rectangle(m, cv::Rect(0, 0, static_cast<int>(text.size()) * 9 + 8, 20), cv::Scalar(0, 0, 0),
                cv::FILLED);
  cv::putText(m, text, {4, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
}

cv::Mat fitHeight(const cv::Mat& m, int h) {
  cv::Mat out;
  cv::resize(m, out, cv::Size(std::max(1, m.cols * h / m.rows), h), 0, 0, cv::INTER_AREA);
  return out;
}

}  // namespace

std::vector<uint8_t> semanticToRgb(const std::vector<uint8_t>& semantic) {
  std::vector<uint8_t> rgb(semantic.size() * 3);
  const auto& pal = semanticPalette();
  for (size_t i = 0; i < semantic.size(); ++i) {
    const auto& c = pal[semantic[i] < kSemanticClasses ? semantic[i] : 0];
    rgb[3 * i] = c[0];
    rgb[3 * i + 1] = c[1];
    rgb[3 * i + 2] = c[2];
  }
  return rgb;
}

void writeCameraImages(const std::string& dir, const CameraImage& img) {
  const std::string base = (std::filesystem::path(dir) / img.camera).string();
  if (!img.rgb.empty()) writeMat(base + "_rgb.png", rgbMat(img.rgb, img.width, img.height));
  if (!img.depth.empty()) {
    cv::Mat d(img.height, img.width, CV_16UC1);
    auto* p = d.ptr<uint16_t>();
    for (size_t i = 0; i < img.depth.size(); ++i)
      p[i] = static_cast<uint16_t>(std::clamp(std::lround(img.depth[i] * 1000.0f), 0L, 65535L));
    writeMat(base + "_depth.png", d);
  }
  if (!img.semantic.empty())
    writeMat(base + "_semantic.png", rgbMat(semanticToRgb(img.semantic), img.width, img.height));
  if (!img.instance.empty()) {
    cv::Mat m(img.height, img.width, CV_16UC1);
    auto* p = m.ptr<uint16_t>();
    for (size_t i = 0; i < img.instance.size(); ++i)
      p[i] = static_cast<uint16_t>(std::min<uint32_t>(img.instance[i], 65535));
    writeMat(base + "_instance.png", m);
  }
}

nlohmann::json cameraJson(const CameraSpec& cam) {
  const Eigen::Matrix3d K = cam.intrinsics();
  const Eigen::Matrix4d T = cam.extrinsics();
  nlohmann::json k = nlohmann::json::array(), t = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) k.push_back({K(r, 0), K(r, 1), K(r, 2)});
  for (int r = 0; r < 4; ++r) t.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return {{"name", cam.name},      {"width", cam.width}, {"height", cam.height},
          {"intrinsics", k},       {"extrinsics", t},    {"hfov_deg", cam.hfov_deg},
          {"outputs", cam.outputs}};
}

void writeContactSheet(const std::string& path, const std::vector<CameraImage>& cams,
                       const BevFrame& bev, const std::string& title) {
  const int h = cams.size() > 1 ? 150 : 240;
  std::vector<cv::Mat> rows;
  for (const auto& c : cams) {
    std::vector<cv::Mat> tiles;
    if (!c.rgb.empty()) tiles.push_back(fitHeight(rgbMat(c.rgb, c.width, c.height), h));
    if (!c.semantic.empty())
      tiles.push_back(fitHeight(rgbMat(semanticToRgb(c.semantic), c.width, c.height), h));
    if (!c.depth.empty()) tiles.push_back(fitHeight(depthView(c), h));
    const char* names[] = {"rgb", "semantic", "depth"};
    for (size_t i = 0; i < tiles.size(); ++i) label(tiles[i], c.camera + " " + names[i]);
    cv::Mat row;
    cv::hconcat(tiles, row);
    rows.push_back(row);
  }
  // BEV row: colour label, vehicle/pedestrian centre heatmap, route map (all 3x up).
  const int s = 3 * kBevSize / 2;
  cv::Mat bev_rgb = rgbMat(bevToRgb(bev.label), kBevSize, kBevSize);
  cv::resize(bev_rgb, bev_rgb, cv::Size(s, s), 0, 0, cv::INTER_NEAREST);
  cv::Mat heat(kBevSize, kBevSize, CV_8UC1);
  for (int i = 0; i < kBevSize * kBevSize; ++i)
    heat.data[i] = static_cast<uint8_t>(255 * std::clamp(bev.instances.centre[i], 0.0f, 1.0f));
  cv::applyColorMap(heat, heat, cv::COLORMAP_JET);
  cv::resize(heat, heat, cv::Size(s, s), 0, 0, cv::INTER_NEAREST);
  cv::Mat route(kRouteSize, kRouteSize, CV_8UC1, const_cast<uint8_t*>(bev.route.data()));
  cv::Mat route_c;
  cv::cvtColor(route, route_c, cv::COLOR_GRAY2BGR);
  cv::resize(route_c, route_c, cv::Size(s, s), 0, 0, cv::INTER_NEAREST);
  label(bev_rgb, "BEV label");
  label(heat, "BEV instance centres");
  label(route_c, "route map");
  std::vector<cv::Mat> bev_tiles{bev_rgb, heat, route_c};
  cv::Mat bev_row;
  cv::hconcat(bev_tiles, bev_row);
  rows.push_back(bev_row);
  int width = 0;
  for (const auto& r : rows) width = std::max(width, r.cols);
  cv::Mat header(28, width, CV_8UC3, cv::Scalar(245, 245, 245));
  cv::putText(header, title, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(20, 20, 20), 1,
              cv::LINE_AA);
  std::vector<cv::Mat> padded{header};
  for (auto& r : rows) {
    cv::Mat p(r.rows, width, CV_8UC3, cv::Scalar(30, 30, 30));
    r.copyTo(p(cv::Rect(0, 0, r.cols, r.rows)));
    padded.push_back(p);
  }
  cv::Mat sheet;
  cv::vconcat(padded, sheet);
  writeMat(path, sheet);
}

}  // namespace dt
