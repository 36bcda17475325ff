#include "eval/video.h"

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "agents/route_cursor.h"
#include "world/bev.h"
#include "world/render/renderer.h"
#include "world/rig.h"

namespace dt {

namespace fs = std::filesystem;

namespace {

constexpr int kWidth = 832, kCamHeight = 320, kTile = 256, kFuture = 192, kFutures = 3;

cv::Mat rgbToBgr(const uint8_t* rgb, int rows, int cols) {
  cv::Mat m(rows, cols, CV_8UC3, const_cast<uint8_t*>(rgb)), bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Mat tile(const cv::Mat& img, int size = kTile) {
  cv::Mat out;
  cv::resize(img, out, cv::Size(size, size), 0, 0, cv::INTER_NEAREST);
  return out;
}

// A decoded class map (S x S, class per pixel) in the BEV palette, BGR.
cv::Mat classesToBgr(const std::vector<uint8_t>& classes, int S) {
  cv::Mat m(S, S, CV_8UC3);
  for (int i = 0; i < S * S; ++i) {
    const BevColour c = bevPalette(std::min<int>(classes[static_cast<size_t>(i)], 7));
    m.at<cv::Vec3b>(i / S, i % S) = {c.b, c.g, c.r};
  }
  return m;
}

void text(cv::Mat& img, const std::string& s, int row) {
  cv::putText(img, s, {6, 16 + 18 * row}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {255, 255, 255}, 1,
              cv::LINE_AA);
}

}  // namespace

struct VideoSink::Impl {
  std::string path, partial;
  TownPtr town;
  Agent& agent;
  RouteCursor cursor;
  BevRenderer bev;
  Rig rig = loadRig("front");
  cv::VideoWriter writer;
  uint64_t frames = 0;
  Impl(const std::string& p, const TownPtr& t, const Route& r, Agent& a)
      : path(p), town(t), agent(a), cursor(r, *t), bev(t) {}
};

VideoSink::VideoSink(const std::string& path, const TownPtr& town, const Route& route, Agent& agent)
    : impl_(std::make_unique<Impl>(path, town, route, agent)) {
  const fs::path p(path);
  if (p.extension() != ".mp4") throw std::invalid_argument("video path must end in .mp4: " + path);
  impl_->partial = (p.parent_path() / (p.stem().string() + ".partial.mp4")).string();
  agent.keepView();
}

VideoSink::~VideoSink() {
  if (impl_->writer.isOpened()) {  // an episode that never ended: leave no half file
    impl_->writer.release();
    std::error_code ec;
    fs::remove(impl_->partial, ec);
  }
}

uint64_t VideoSink::frames() const { return impl_->frames; }

void VideoSink::tick(const World& world, int ego, const VehicleControl& applied) {
  Impl& d = *impl_;
  if (!d.writer.isOpened()) {
    fs::create_directories(fs::path(d.partial).parent_path());
    const double fps = 1.0 / world.config().tick_s;
    if (!d.writer.open(d.partial, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                       cv::Size(kWidth, kCamHeight + kTile + kFuture)))
      throw std::runtime_error(d.partial + ": OpenCV cannot write MP4 here");
  }
  const ActorState& e = world.actor(ego);
  d.cursor.update(Vec2(e.position[0], e.position[1]));
  const std::vector<CameraImage> cams =
      sharedRenderer(d.town).render(world, ego, d.rig, world.config().weather, world.tickIndex());
  cv::Mat cam = rgbToBgr(cams.front().rgb.data(), cams.front().height, cams.front().width);
  cv::resize(cam, cam, cv::Size(kWidth, kCamHeight), 0, 0, cv::INTER_AREA);
  const Pose2 pose = poseOf(e);
  const BevLabel label = d.bev.label(world.snapshot(), pose, ego);
  cv::Mat gt = tile(rgbToBgr(bevToRgb(label).data(), kBevSize, kBevSize));
  text(gt, "ground truth", 0);
  cv::Mat belief(kTile, kTile, CV_8UC3, cv::Scalar(0, 0, 0));
  const AgentView* v = d.agent.belief();
  if (v && v->bev_size > 0) {
    belief = tile(classesToBgr(v->bev_classes, v->bev_size));
    text(belief, v->imagined ? "decoded (imagined)" : "decoded", 0);
  } else {
    text(belief, "no learned BEV", 0);
  }
  cv::Mat panel(kTile, kWidth - 2 * kTile, CV_8UC3, cv::Scalar(30, 30, 30));
  const std::vector<uint8_t> route = renderRouteMap(d.cursor.mapPoints(), pose);
  cv::Mat rm(kRouteSize, kRouteSize, CV_8UC1, const_cast<uint8_t*>(route.data())), rmc;
  cv::cvtColor(rm, rmc, cv::COLOR_GRAY2BGR);
  cv::resize(rmc, rmc, cv::Size(128, 128), 0, 0, cv::INTER_NEAREST);
  rmc.copyTo(panel(cv::Rect(panel.cols - 128 - 6, 6, 128, 128)));
  char buf[160];
  text(panel, d.agent.name().substr(0, 34), 0);
  std::snprintf(buf, sizeof buf, "t %.1f s  speed %.1f m/s", world.time(), e.speed);
  text(panel, buf, 8);
  std::snprintf(buf, sizeof buf, "throttle %.2f brake %.2f", applied.throttle, applied.brake);
  text(panel, buf, 9);
  std::snprintf(buf, sizeof buf, "steer %+.2f", applied.steer);
  text(panel, buf, 10);
  text(panel, "route map", 1);
  // The futures the model imagined a while ago for this moment, beside the
  // ground truth above: what it expected against what happened.
  std::vector<cv::Mat> row;
  const size_t shown = v ? std::min<size_t>(v->futures.size(), kFutures) : 0;
  for (size_t k = 0; k < kFutures; ++k) {
    cv::Mat f(kFuture, kFuture, CV_8UC3, cv::Scalar(0, 0, 0));
    if (k < shown) {
      f = tile(classesToBgr(v->futures[k], v->bev_size), kFuture);
      text(f, "future " + std::to_string(k + 1), 0);
    }
    row.push_back(f);
  }
  cv::Mat info(kFuture, kWidth - kFutures * kFuture, CV_8UC3, cv::Scalar(30, 30, 30));
  if (shown > 0) {
    std::snprintf(buf, sizeof buf, "imagined %.1f s ago", v->future_age_s);
    text(info, buf, 0);
    text(info, "for now, from the prior", 1);
    text(info, "on its own actions", 2);
    text(info, "(compare: ground truth)", 3);
  } else {
    text(info, "no imagined futures", 0);
  }
  row.push_back(info);
  cv::Mat bottom, futures, frame;
  cv::hconcat(std::vector<cv::Mat>{gt, belief, panel}, bottom);
  cv::hconcat(row, futures);
  cv::vconcat(std::vector<cv::Mat>{cam, bottom, futures}, frame);
  d.writer.write(frame);
  ++d.frames;
}

void VideoSink::end(const World&, int) {
  Impl& d = *impl_;
  if (!d.writer.isOpened()) return;
  d.writer.release();
  fs::rename(d.partial, d.path);
}

}  // namespace dt
