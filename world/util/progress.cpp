#include "world/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dt {

ProgressBar::ProgressBar(double total, std::string unit, std::string rate_unit)
    : tty_(isatty(fileno(stderr)) != 0),
      total_(std::max(total, 1e-9)),
      unit_(std::move(unit)),
      rate_unit_(std::move(rate_unit)) {}

ProgressBar::~ProgressBar() { clear(); }

void ProgressBar::update(double done, double counted) {
  done_ = std::clamp(done, 0.0, total_);
  counted_ = counted;
  if (!tty_) return;
  const auto now = clk::now();
  if (now - last_draw_ < std::chrono::milliseconds(250)) return;
  last_draw_ = now;
  draw();
}

void ProgressBar::setTotal(double total) { total_ = std::max(total, 1e-9); }

void ProgressBar::clear() const {
  if (tty_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }
}

double ProgressBar::rate() const {
  const double s = std::chrono::duration<double>(clk::now() - t0_).count();
  return s > 0 ? counted_ / s : 0;
}

double ProgressBar::secondsLeft() const {
  const double s = std::chrono::duration<double>(clk::now() - t0_).count();
  return done_ > 0 ? s / done_ * (total_ - done_) : -1;
}

std::string ProgressBar::clock(double seconds) {
  if (!(seconds >= 0)) return "--";
  const long s = std::lround(seconds);
  char b[32];
  if (s >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", s / 3600, s / 60 % 60);
  else
    std::snprintf(b, sizeof b, "%ldm%02lds", s / 60, s % 60);
  return b;
}

std::string ProgressBar::eta() const { return clock(secondsLeft()); }

void ProgressBar::draw() const {
  constexpr int kWidth = 24;
  std::string bar(kWidth, '.');
  const int full = static_cast<int>(std::floor(done_ / total_ * kWidth));
  for (int i = 0; i < std::min(full, kWidth); ++i) bar[static_cast<size_t>(i)] = '#';
  const int current = std::min(static_cast<int>(std::floor(done_)) + 1, static_cast<int>(total_));
  std::fprintf(stderr, "\r\033[K[%s] %s %d/%.0f, %.1f %s, ETA %s", bar.c_str(), unit_.c_str(),
               current, total_, rate(), rate_unit_.c_str(), eta().c_str());
  std::fflush(stderr);
}

}  // namespace dt
