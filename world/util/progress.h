// Progress of a long job (collect's episodes, train's steps, eval's
// episodes): on a terminal (stderr a tty) a bar redrawn at most 4 times a
// second with the rate and the time left; elsewhere nothing, and the job's
// own periodic log lines carry the same rate and ETA (eta()). clear() before
// printing a log line over the bar.
#pragma once

#include <chrono>
#include <string>

namespace dt {

class ProgressBar {
 public:
  // `total` units of work (`unit` names them in the bar: "episode",
  // "step"); `rate_unit` what the rate counts ("frames/s").
  ProgressBar(double total, std::string unit, std::string rate_unit);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // `done` units so far (fractions for one under way), `counted` the rate's
  // count so far; redraws on a terminal when due.
  void update(double done, double counted);
  void clear() const;
  // A total that moves (a schedule fitted to a time budget).
  void setTotal(double total);
  // The rate's count per second and the seconds left, from the mean so far.
  double rate() const;
  double secondsLeft() const;
  // "12m05s" for the seconds left ("--" before any work is done).
  std::string eta() const;
  static std::string clock(double seconds);
  bool terminal() const { return tty_; }

 private:
  using clk = std::chrono::steady_clock;
  void draw() const;
  bool tty_;
  double total_, done_ = 0, counted_ = 0;
  std::string unit_, rate_unit_;
  clk::time_point t0_ = clk::now(), last_draw_{};
};

}  // namespace dt
