// FIERY's Video Panoptic Quality (learning/data/vpq.h) on hand-made frames: boxes
// with a centre peak and offsets pointing at it become instances; a perfect
// prediction scores 1, none scores 0, a half-overlapping one counts as FP + FN,
// and an identity switch costs the step where it happens.
#include <gtest/gtest.h>

#include <cmath>

#include "learning/data/vpq.h"

namespace dt {
namespace {

constexpr int S = 32;

struct Box {
  int r0, c0, h, w;
  double cr, cc;  // the centre peak
};

InstanceFrame frame(const std::vector<Box>& boxes) {
  InstanceFrame f;
  f.size = S;
  f.mask.assign(S * S, 0);
  f.centre.assign(S * S, 0);
  f.offset.assign(2 * S * S, 0);
  for (const Box& b : boxes)
    for (int y = b.r0; y < b.r0 + b.h; ++y)
      for (int x = b.c0; x < b.c0 + b.w; ++x) {
        const size_t i = static_cast<size_t>(y * S + x);
        f.mask[i] = 1;
        f.offset[i] = static_cast<float>(b.cr - y);
        f.offset[S * S + i] = static_cast<float>(b.cc - x);
      }
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x)
      for (const Box& b : boxes) {
        const double d2 = (y - b.cr) * (y - b.cr) + (x - b.cc) * (x - b.cc);
        float& c = f.centre[static_cast<size_t>(y * S + x)];
        c = std::max(c, static_cast<float>(std::exp(-d2 / (2 * 1.5 * 1.5))));
      }
  return f;
}

TEST(Vpq, BoxesWithCentresBecomeInstances) {
  const InstanceMap m = extractInstances(frame({{2, 2, 6, 4, 5, 4}, {2, 10, 6, 4, 5, 12}}));
  ASSERT_EQ(m.centres.size(), 2u);
  EXPECT_EQ(m.centres[0][0], 5);
  EXPECT_EQ(m.centres[0][1], 4);
  EXPECT_EQ(m.id[static_cast<size_t>(3 * S + 3)], 1);
  EXPECT_EQ(m.id[static_cast<size_t>(3 * S + 11)], 2);
  EXPECT_EQ(m.id[static_cast<size_t>(20 * S + 20)], 0);  // background
  EXPECT_EQ(std::count(m.id.begin(), m.id.end(), 1), 24);
}

TEST(Vpq, PerfectIsOneNothingIsZero) {
  // One car moving 2 px a step, another parked.
  std::vector<InstanceFrame> gt, empty;
  for (int t = 0; t < 3; ++t) {
    gt.push_back(frame({{4, 4 + 2 * t, 4, 8, 5.5, 7.5 + 2 * t}, {20, 20, 4, 8, 21.5, 23.5}}));
    empty.push_back(frame({}));
  }
  VpqAccumulator perfect(3), none(3);
  perfect.add(gt, gt);
  none.add(empty, gt);
  EXPECT_NEAR(perfect.vpq(), 1.0, 1e-12);
  EXPECT_EQ(perfect.counts()[2].tp, 2);
  EXPECT_EQ(none.vpq(), 0.0);
  EXPECT_EQ(none.counts()[1].fn, 2);
  EXPECT_EQ(none.counts()[1].fp, 0);
  EXPECT_THROW(perfect.add(gt, {}), std::invalid_argument);
}

TEST(Vpq, HalfOverlapIsAMissAndAFalseAlarm) {
  // Predicted 4 columns to the side of an 8-wide box: IoU 4 / 12 < 0.5.
  VpqAccumulator v(1);
  v.add({frame({{4, 8, 4, 8, 5.5, 11.5}})}, {frame({{4, 4, 4, 8, 5.5, 7.5}})});
  EXPECT_EQ(v.counts()[0].tp, 0);
  EXPECT_EQ(v.counts()[0].fp, 1);
  EXPECT_EQ(v.counts()[0].fn, 1);
  EXPECT_EQ(v.vpq(), 0.0);
  // Shifted by one column: IoU 7 / 9, a true positive of that IoU; PQ = IoU.
  VpqAccumulator w(1);
  w.add({frame({{4, 5, 4, 8, 5.5, 8.5}})}, {frame({{4, 4, 4, 8, 5.5, 7.5}})});
  EXPECT_NEAR(w.vpq(), 28.0 / 36.0, 1e-12);
}

TEST(Vpq, AnIdentitySwitchCostsItsStep) {
  // The predicted car's centre jumps 6 px inside the same box at step 1 (farther
  // than link_px): a new predicted track for the same ground-truth car.
  const Box car{4, 4, 8, 12, 7.5, 9.5}, jumped{4, 4, 8, 12, 7.5, 15.5};
  VpqAccumulator v(3);
  v.add({frame({car}), frame({jumped}), frame({jumped})},
        {frame({car}), frame({car}), frame({car})});
  const std::vector<double> pq = v.pq();
  EXPECT_NEAR(pq[0], 1.0, 1e-12);
  EXPECT_EQ(v.counts()[1].tp, 0);  // the switch
  EXPECT_EQ(v.counts()[1].fp, 1);
  EXPECT_EQ(v.counts()[1].fn, 1);
  EXPECT_NEAR(pq[2], 1.0, 1e-12);  // the new identity, kept, counts again
  EXPECT_NEAR(v.vpq(), 2.0 / 3.0, 1e-12);
}

TEST(Vpq, ConnectedComponentsAreInstancesCentredOnTheirCentroids) {
  // Two blobs, one diagonal pair (8-connected: one instance), one lone pixel.
  std::vector<uint8_t> mask(6 * 6, 0);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) mask[static_cast<size_t>(r * 6 + c)] = 1;
  mask[2 * 6 + 2] = 1;  // touches (1, 1) diagonally
  mask[5 * 6 + 5] = 1;
  const InstanceMap m = componentInstances(mask, 6);
  ASSERT_EQ(m.centres.size(), 2u);
  EXPECT_EQ(m.id[0], 1);
  EXPECT_EQ(m.id[2 * 6 + 2], 1);
  EXPECT_EQ(m.id[5 * 6 + 5], 2);
  EXPECT_EQ(m.id[3], 0);
  EXPECT_NEAR(m.centres[0][0], 0.8, 1e-12);  // rows 0, 0, 1, 1, 2 over 5 pixels
  EXPECT_NEAR(m.centres[1][1], 5.0, 1e-12);
  // Made instances score as extracted ones do: the same maps are a perfect match.
  VpqAccumulator v(2);
  v.add(std::vector<InstanceMap>{m, m}, std::vector<InstanceMap>{m, m});
  EXPECT_NEAR(v.vpq(), 1.0, 1e-12);
  // Against nothing: false positives only.
  VpqAccumulator none(1);
  none.add(std::vector<InstanceMap>{m},
           std::vector<InstanceMap>{componentInstances(std::vector<uint8_t>(36, 0), 6)});
  EXPECT_EQ(none.counts()[0].fp, 2);
  EXPECT_EQ(none.pq()[0], 0.0);
}

}  // namespace
}  // namespace dt
