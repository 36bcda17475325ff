// BEV labels and route maps as pictures: the palette, RGB images and PNG files.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "world/bev.h"
#include "world/util/io.h"

namespace dt {

namespace {
constexpr int kPixels = kBevSize * kBevSize;
}  // namespace

BevColour bevPalette(int cls) {
  static const BevColour colours[kBevClasses] = {{20, 20, 20},   {110, 110, 110}, {240, 240, 240},
                                                 {40, 110, 240}, {240, 60, 200},  {40, 200, 60},
                                                 {240, 200, 30}, {220, 40, 40}};
  if (cls < 0 || cls >= kBevClasses)
    throw std::runtime_error("no BEV class " + std::to_string(cls));
  return colours[cls];
}

std::string bevClassColor(int cls) {
  const BevColour c = bevPalette(cls);
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}

std::vector<uint8_t> bevClassMap(const BevLabel& label, int size) {
  if (label.bits.size() != static_cast<size_t>(kPixels))
    throw std::runtime_error("bevClassMap: expected a 192 x 192 label");
  if (size < 1 || kBevSize % size != 0)
    throw std::invalid_argument("bevClassMap: " + std::to_string(size) + " does not divide " +
                                std::to_string(kBevSize));
  uint8_t top[256];
  for (int v = 0; v < 256; ++v) {
    top[v] = 0;
    for (int k = 1; k < kBevClasses; ++k)
      if ((v >> k) & 1) top[v] = static_cast<uint8_t>(k);
  }
  const int f = kBevSize / size;
  std::vector<uint8_t> out(static_cast<size_t>(size * size), 0);
  for (int r = 0; r < kBevSize; ++r)
    for (int c = 0; c < kBevSize; ++c) {
      uint8_t& o = out[static_cast<size_t>((r / f) * size + c / f)];
      o = std::max(o, top[label.at(r, c)]);
    }
  return out;
}

const std::vector<int>& bevScoredClasses() {
  static const std::vector<int> c = {kBevRoad, kBevLaneMarking, kBevVehicle, kBevPedestrian};
  return c;
}

std::vector<uint8_t> bevToRgb(const BevLabel& label) {
  if (label.bits.size() != static_cast<size_t>(kPixels))
    throw std::runtime_error("bevToRgb: expected a 192 x 192 label");
  // Painted bottom to top: the last class set in this order shows.
  static const int order[kBevClasses] = {kBevBackground, kBevRoad, kBevLaneMarking, kBevGreen,
                                         kBevYellow,     kBevRed,  kBevVehicle,     kBevPedestrian};
  BevColour lut[256];
  for (int v = 0; v < 256; ++v) {
    lut[v] = bevPalette(kBevBackground);
    for (int cls : order)
      if ((v >> cls) & 1) lut[v] = bevPalette(cls);
  }
  std::vector<uint8_t> rgb(3 * kPixels);
  for (int i = 0; i < kPixels; ++i) {
    const BevColour& c = lut[label.bits[static_cast<size_t>(i)]];
    rgb[3 * i] = c.r, rgb[3 * i + 1] = c.g, rgb[3 * i + 2] = c.b;
  }
  return rgb;
}

void writePng(const std::string& path, const Image& img) {
  if ((img.channels != 1 && img.channels != 3) || img.rows <= 0 || img.cols <= 0 ||
      img.data.size() != static_cast<size_t>(img.rows * img.cols * img.channels))
    throw std::runtime_error("writePng: bad image for " + path);
  cv::Mat m(img.rows, img.cols, img.channels == 1 ? CV_8U : CV_8UC3,
            const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  if (img.channels == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> png;
  if (!cv::imencode(".png", img.channels == 3 ? bgr : m, png))
    throw std::runtime_error("could not encode " + path);
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

Image readPng(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  const std::vector<uchar> bytes((std::istreambuf_iterator<char>(f)),
                                 std::istreambuf_iterator<char>());
  const cv::Mat m = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (m.empty() || m.depth() != CV_8U) throw std::runtime_error("not an 8-bit image: " + path);
  cv::Mat out;
  if (m.channels() == 1) {
    out = m;
  } else if (m.channels() == 3) {
    cv::cvtColor(m, out, cv::COLOR_BGR2RGB);
  } else if (m.channels() == 4) {
    cv::cvtColor(m, out, cv::COLOR_BGRA2RGB);
  } else {
    throw std::runtime_error("unsupported channel count in " + path);
  }
  out = out.isContinuous() ? out : out.clone();
  Image img{out.rows, out.cols, out.channels(), {}};
  img.data.assign(out.ptr<uint8_t>(), out.ptr<uint8_t>() + out.total() * out.elemSize());
  return img;
}

void writeBevPng(const std::string& path, const BevLabel& label) {
  writePng(path, {kBevSize, kBevSize, 3, bevToRgb(label)});
}

void writeRoutePng(const std::string& path, const std::vector<uint8_t>& route) {
  if (route.size() != static_cast<size_t>(kRouteSize * kRouteSize))
    throw std::runtime_error("writeRoutePng: expected a 64 x 64 route map");
  writePng(path, {kRouteSize, kRouteSize, 1, route});
}

void writeHeatmapPng(const std::string& path, const std::vector<float>& centre) {
  if (centre.size() != static_cast<size_t>(kPixels))
    throw std::runtime_error("writeHeatmapPng: expected a 192 x 192 heatmap");
  std::vector<uint8_t> grey(kPixels);
  for (int i = 0; i < kPixels; ++i) {
    const float v = centre[static_cast<size_t>(i)];
    grey[static_cast<size_t>(i)] = static_cast<uint8_t>(
        std::lround(255.0 * std::clamp(std::isfinite(v) ? v : 0.0f, 0.0f, 1.0f)));
  }
  writePng(path, {kBevSize, kBevSize, 1, std::move(grey)});
}

}  // namespace dt
