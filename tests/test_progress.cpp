// The progress bar's arithmetic: the time left from the mean so far, a total
// that moves, and its clock text.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "world/util/progress.h"

using namespace dt;

TEST(ProgressBar, ClockText) {
  EXPECT_EQ(ProgressBar::clock(0), "0m00s");
  EXPECT_EQ(ProgressBar::clock(65.4), "1m05s");
  EXPECT_EQ(ProgressBar::clock(3599), "59m59s");
  EXPECT_EQ(ProgressBar::clock(3 * 3600 + 7 * 60 + 20), "3h07m");
  EXPECT_EQ(ProgressBar::clock(-1), "--");
}

TEST(ProgressBar, TimeLeftIsTheMeanSoFarTimesWhatIsLeft) {
  ProgressBar bar(4, "episode", "ticks/s");
  EXPECT_EQ(bar.eta(), "--");  // nothing done yet
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  bar.update(1, 50);
  const double left = bar.secondsLeft();
  EXPECT_GT(left, 3 * 0.09);
  EXPECT_LT(left, 3 * 0.5);
  EXPECT_GT(bar.rate(), 50 / 0.5);
  EXPECT_LT(bar.rate(), 50 / 0.09);
  bar.setTotal(2);  // the end moved closer: one unit left instead of three
  EXPECT_LT(bar.secondsLeft(), left / 2);
  bar.update(10, 60);  // clamped to the total
  EXPECT_DOUBLE_EQ(bar.secondsLeft(), 0);
}
