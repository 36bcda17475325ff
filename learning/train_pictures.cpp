#include "learning/train_pictures.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string_view>
#include <vector>

#include "learning/model/lift_splat.h"
#include "world/bev.h"
#include "world/render/semantic.h"
#include "world/util/io.h"

namespace dt::mile {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

cv::Mat classImage(const Tensor& cls /* (S, S) int64 */) {
  const Tensor c = cls.to(torch::kInt64).contiguous();
  const int S = static_cast<int>(c.size(0));
  cv::Mat img(S, S, CV_8UC3);
  const int64_t* p = c.data_ptr<int64_t>();
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const BevColour col = bevPalette(static_cast<int>(std::clamp<int64_t>(p[y * S + x], 0, 7)));
      img.at<cv::Vec3b>(y, x) = {col.b, col.g, col.r};
    }
  return img;
}

void label(cv::Mat& img, const std::string& s) {
  cv::putText(img, s, {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1, cv::LINE_AA);
}

// Depth in metres (h, w) as a colour map over [0, max] at (rows, cols); NaN black.
cv::Mat depthImage(const Tensor& metres, double max, int rows, int cols) {
  const Tensor m = metres.to(torch::kFloat32).contiguous();
  const Tensor unknown = m.isnan().to(torch::kUInt8).contiguous();
  const int h = static_cast<int>(m.size(0)), w = static_cast<int>(m.size(1));
  const cv::Mat d(h, w, CV_32F, m.data_ptr<float>()),
      mask(h, w, CV_8U, unknown.data_ptr<uint8_t>());
  cv::Mat u8, colour, out;
  d.convertTo(u8, CV_8U, 255.0 / max);
  cv::applyColorMap(u8, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), mask);
  cv::resize(colour, out, cv::Size(cols, rows), 0, 0, cv::INTER_NEAREST);
  return out;
}

// A tile of S x S: camera 0 of sequence 0 at step t on top, `mid` and
// `bottom` (each S x S / 3) below it.
cv::Mat cameraTile(const Batch& batch, int64_t t, int S, const cv::Mat& mid,
                   const cv::Mat& bottom) {
  const int h = S / 3;
  const Tensor rgb =
      batch.obs.image[0][t][0].permute({1, 2, 0}).mul(255).to(torch::kUInt8).contiguous();
  const cv::Mat img(static_cast<int>(rgb.size(0)), static_cast<int>(rgb.size(1)), CV_8UC3,
                    rgb.data_ptr<uint8_t>());
  cv::Mat bgr, top;
  cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
  cv::resize(bgr, top, cv::Size(S, h), 0, 0, cv::INTER_AREA);
  cv::Mat tile(S, S, CV_8UC3, cv::Scalar(0, 0, 0));
  top.copyTo(tile(cv::Rect(0, 0, S, h)));
  mid.copyTo(tile(cv::Rect(0, h, S, h)));
  bottom.copyTo(tile(cv::Rect(0, 2 * h, S, h)));
  return tile;
}

// With loss.depth: camera 0 of sequence 0 at step t over its depth (bins'
// range only) and the lifting's expected depth, a tile of S x S.
cv::Mat depthTile(const MileConfig& c, const Batch& batch, const MileOutput& out, int64_t t,
                  int S) {
  const int h = S / 3;
  const double half = c.depth.step() / 2;
  Tensor gt = batch.targets.depth[0][t][0].clone();
  gt.masked_fill_(gt.lt(c.depth.min - half) | gt.ge(c.depth.max - half), NAN);
  const Tensor probs = out.depth[0][t][0].to(torch::kFloat32).softmax(0);  // (D, Hf, Wf)
  const Tensor pred = (probs * depthBins(c).to(torch::kFloat32).view({-1, 1, 1})).sum(0);
  cv::Mat mid = depthImage(gt, c.depth.max, h, S), bottom = depthImage(pred, c.depth.max, h, S);
  label(mid, "depth");
  label(bottom, "lifted");
  return cameraTile(batch, t, S, mid, bottom);
}

// Camera classes (H, W) int64 as the semantic camera's colours of each
// group's main class, at (rows, cols).
cv::Mat cameraClassImage(const Tensor& classes, int rows, int cols) {
  static const SemanticClass shown[kCameraClasses] = {
      SemanticClass::Building,    SemanticClass::Road,    SemanticClass::RoadLine,
      SemanticClass::Sidewalk,    SemanticClass::Vehicle, SemanticClass::Pedestrian,
      SemanticClass::TrafficLight};
  const Tensor c = classes.to(torch::kInt64).contiguous();
  const int h = static_cast<int>(c.size(0)), w = static_cast<int>(c.size(1));
  const int64_t* p = c.data_ptr<int64_t>();
  cv::Mat img(h, w, CV_8UC3), out;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int k = static_cast<int>(std::clamp<int64_t>(p[y * w + x], 0, kCameraClasses - 1));
      const auto& col = semanticPalette()[static_cast<size_t>(shown[k])];
      img.at<cv::Vec3b>(y, x) = {col[2], col[1], col[0]};
    }
  cv::resize(img, out, cv::Size(cols, rows), 0, 0, cv::INTER_NEAREST);
  return out;
}

// With loss.camera_segmentation: camera 0 of sequence 0 at step t over its
// camera classes and the head's (upsampled as the loss does), a tile of S x S.
cv::Mat cameraClassTile(const Batch& batch, const MileOutput& out, int64_t t, int S) {
  const int h = S / 3;
  const Tensor gt = batch.targets.semantic[0][t][0];
  namespace F = torch::nn::functional;
  const Tensor pred = F::interpolate(out.camera[0][t][0].to(torch::kFloat32).unsqueeze(0),
                                     F::InterpolateFuncOptions()
                                         .size(std::vector<int64_t>{gt.size(0), gt.size(1)})
                                         .mode(torch::kBilinear)
                                         .align_corners(false))
                          .squeeze(0)
                          .argmax(0);
  cv::Mat mid = cameraClassImage(gt, h, S), bottom = cameraClassImage(pred, h, S);
  label(mid, "camera classes");
  label(bottom, "camera head");
  return cameraTile(batch, t, S, mid, bottom);
}

}  // namespace

RngFork::RngFork() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  saved = gen.get_state();
}

RngFork::~RngFork() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(saved);
}

void writePictures(MileModel& model, const Batch& batch, const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  const RngFork fork;
  torch::NoGradGuard ng;
  model->eval();
  const MileOutput out = model->forward(batch.obs, batch.applied);
  model->train();
  if (!out.bev.logits.defined()) return;
  const int64_t T = out.bev.logits.size(1);
  const int64_t S = batch.targets.bev.size(2);
  auto up = [&](const Tensor& logits /* (C, s, s) */) {
    Tensor cls = logits.argmax(0);
    if (cls.size(0) != S)
      cls = torch::nn::functional::interpolate(cls.to(torch::kFloat32).unsqueeze(0).unsqueeze(0),
                                               torch::nn::functional::InterpolateFuncOptions()
                                                   .size(std::vector<int64_t>{S, S})
                                                   .mode(torch::kNearest))
                .squeeze()
                .to(torch::kInt64);
    return classImage(cls);
  };
  std::vector<cv::Mat> row_gt, row_pred, row_imag, row_depth, row_lifted, row_camera;
  const bool depth = out.depth.defined() && batch.targets.depth.defined();
  const bool camera = out.camera.defined() && batch.targets.semantic.defined();
  const int64_t t0 = std::max<int64_t>(0, T / 2 - 1);
  Imagination im;
  bool imagined = false;
  if (out.h.defined() && T > 1) {
    im = model->imagine(out.h.select(1, t0).slice(0, 0, 1), out.s.select(1, t0).slice(0, 0, 1),
                        static_cast<int>(T - 1 - t0), 1,
                        out.read.defined() ? out.read.select(1, t0).slice(0, 0, 1) : out.read);
    imagined = true;
  }
  for (int64_t t = 0; t < T; ++t) {
    cv::Mat gt = classImage(batch.targets.bev[0][t]), pr = up(out.bev.logits[0][t]);
    label(gt, "GT t" + std::to_string(t));
    label(pr, "pred");
    row_gt.push_back(gt);
    row_pred.push_back(pr);
    cv::Mat ig(static_cast<int>(S), static_cast<int>(S), CV_8UC3, cv::Scalar(0, 0, 0));
    if (imagined && t > t0) {
      ig = up(im.bev.logits[0][0][t - t0 - 1]);
      label(ig, "imagined");
    }
    row_imag.push_back(ig);
    if (depth) row_depth.push_back(depthTile(model->config(), batch, out, t, static_cast<int>(S)));
    if (camera) row_camera.push_back(cameraClassTile(batch, out, t, static_cast<int>(S)));
    if (out.lifted.defined()) {
      row_lifted.push_back(up(out.lifted[0][t]));
      label(row_lifted.back(), "lifted head");
    }
  }
  cv::Mat a, b, c, d, e, sheet;
  cv::hconcat(row_gt, a);
  cv::hconcat(row_pred, b);
  cv::hconcat(row_imag, c);
  std::vector<cv::Mat> rows{a, b, c};
  if (!row_lifted.empty()) {
    cv::hconcat(row_lifted, e);
    rows.push_back(e);
  }
  if (depth) {
    cv::hconcat(row_depth, d);
    rows.push_back(d);
  }
  if (camera) {
    cv::Mat f;
    cv::hconcat(row_camera, f);
    rows.push_back(f);
  }
  cv::vconcat(rows, sheet);
  std::vector<uchar> png;
  cv::imencode(".png", sheet, png);
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace dt::mile
