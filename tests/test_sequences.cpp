// Training sequences (learning/data/sequences.h) from a freshly collected dataset:
// windows inside usable spans at the model's stride, what each array holds,
// the same batches whatever the threads, resume, and bad settings.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "agents/collect/collect.h"
#include "learning/data/sequences.h"
#include "world/bev.h"
#include "world/episode_file.h"
#include "world/util/input_error.h"

namespace dt {
namespace {

namespace fs = std::filesystem;

const std::string& dataset() {
  // One per process (ctest runs each test in its own, maybe two at once), removed at exit.
  struct Dir {
    std::string path;
    ~Dir() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const Dir dir{[] {
    const std::string d =
        (fs::temp_directory_path() / ("dt_sequences_test_" + std::to_string(::getpid()))).string();
    fs::remove_all(d);
    CollectOptions o;
    o.towns = {"Maple"};
    o.weathers = {"ClearNoon"};
    o.episodes = 2;
    o.max_ticks = 30;
    o.min_usable_s = 1;
    o.out = d;
    collect(o);
    return d;
  }()};
  return dir.path;
}

SequenceSpec spec() {
  SequenceSpec s;
  s.length = 4;
  s.frequency_hz = 5;  // stride 2 at 10 Hz
  s.height = 40;
  s.width = 104;
  return s;
}

TEST(Sequences, WindowsLieInsideUsableSpansAtTheModelStride) {
  const Manifest m = readManifest(dataset());
  SequenceSampler s(m, spec(), 1);
  EXPECT_EQ(s.stride(), 2);
  // 30 frames, a window reaches 6 frames on and its last action target one
  // more (the next frame's control): starts 0..22 in each episode.
  EXPECT_EQ(s.windows(), 2u * 23u);
  for (size_t i = 0; i < s.windows(); ++i) {
    const Window w = s.next();
    EXPECT_LT(w.episode, 2u);
    EXPECT_LE(w.start + 7u, 29u);
  }
  EXPECT_EQ(s.state().epoch, 0u);
  s.next();
  EXPECT_EQ(s.state().epoch, 1u);  // every window once an epoch, then a new order
}

TEST(Sequences, BatchHoldsTheEpisodesFramesResizedWithScaledIntrinsics) {
  SequenceLoader loader(dataset(), spec(), 3, 7, 2, 2);
  const SequenceBatch b = loader.next();
  ASSERT_EQ(b.B, 3);
  ASSERT_EQ(b.N, 1);
  EXPECT_EQ(b.image.size(), 3u * 4 * 1 * 3 * 40 * 104);
  const Window w = b.windows[1];
  const ManifestEpisode& ep = loader.manifest().episodes[w.episode];
  EpisodeReader r((fs::path(dataset()) / ep.file).string());
  for (int t = 0; t < 4; ++t) {
    float speed, action[2];
    std::memcpy(&speed, r.frame("/ego/speed", w.start + 2 * t).data(), 4);
    // The action chosen from frame f is stored with frame f + 1 (the tick it drove).
    std::memcpy(action, r.frame("/expert/action", w.start + 2 * t + 1).data(), 8);
    EXPECT_FLOAT_EQ(b.speed[4 + t], speed);
    EXPECT_FLOAT_EQ(b.action[(4 + t) * 2], action[0]);
    EXPECT_FLOAT_EQ(b.action[(4 + t) * 2 + 1], action[1]);
    // The transition's a_t is what the car drove with; the expert's own here.
    float drove[2];
    std::memcpy(drove, r.frame("/ego/applied_action", w.start + 2 * t + 1).data(), 8);
    EXPECT_FLOAT_EQ(b.applied[(4 + t) * 2], drove[0]);
    EXPECT_FLOAT_EQ(b.applied[(4 + t) * 2 + 1], drove[1]);
    EXPECT_FLOAT_EQ(drove[0], action[0]);
    EXPECT_FLOAT_EQ(drove[1], action[1]);
    const std::vector<uint8_t> bits = r.frame("/bev/label", w.start + 2 * t);
    EXPECT_EQ(0, std::memcmp(&b.bev_bits[(4 + t) * 192 * 192], bits.data(), bits.size()));
  }
  // 832x320 -> 104x40 is 1/8: the focal length and principal point scale with it.
  double K[9];
  std::memcpy(K, r.read("/cameras/front/intrinsics").data(), sizeof K);
  EXPECT_NEAR(b.intrinsics[9 + 0], K[0] / 8, 1e-3);
  EXPECT_NEAR(b.intrinsics[9 + 2], K[2] / 8, 1e-3);
  EXPECT_NEAR(b.intrinsics[9 + 5], K[5] / 8, 1e-3);
  EXPECT_FLOAT_EQ(b.intrinsics[9 + 8], 1.0f);
  // Images in [0, 1] and not blank; the route map is on somewhere.
  float lo = 1, hi = 0;
  for (float v : b.image) lo = std::min(lo, v), hi = std::max(hi, v);
  EXPECT_GE(lo, 0.0f);
  EXPECT_LE(hi, 1.0f);
  EXPECT_GT(hi - lo, 0.3f);
  float route = 0;
  for (float v : b.route_map) route += v;
  EXPECT_GT(route, 10.0f);
}

TEST(Sequences, DepthIsReadOnlyWhenAskedAtTheModelsSize) {
  EXPECT_TRUE(SequenceLoader(dataset(), spec(), 2, 7, 1, 1).next().depth.empty());
  SequenceSpec s = spec();
  s.depth = true;
  SequenceLoader loader(dataset(), s, 2, 7, 1, 1);
  const SequenceBatch b = loader.next();
  ASSERT_EQ(b.depth.size(), 2u * 4 * 1 * 40 * 104);
  // Nearest-pixel resizing: 832x320 -> 104x40 takes one pixel of each 8x8
  // block, so every value is one of the frame's own, in metres.
  const Window w = b.windows[1];
  EpisodeReader r((fs::path(dataset()) / loader.manifest().episodes[w.episode].file).string());
  const std::vector<uint8_t> bytes = r.frame("/cameras/front/depth_mm", w.start + 2 * 3);
  std::vector<uint16_t> mm(bytes.size() / 2);
  std::memcpy(mm.data(), bytes.data(), bytes.size());
  std::vector<float> want(40 * 104);
  modelDepth(mm.data(), 320, 832, 40, 104, want.data());
  const float* got = &b.depth[(4 + 3) * 40 * 104];
  for (size_t i = 0; i < want.size(); ++i) ASSERT_FLOAT_EQ(got[i], want[i]) << i;
  // The camera sees the road close by (bottom rows) and things far off (top).
  EXPECT_LT(got[39 * 104 + 52], 10.0f);
  EXPECT_GT(got[39 * 104 + 52], 1.0f);
  float far = 0;
  for (int x = 0; x < 104; ++x) far = std::max(far, got[x]);
  EXPECT_GT(far, 20.0f);
}

TEST(Sequences, SemanticIsReadOnlyWhenAskedGroupedAtTheModelsSize) {
  EXPECT_TRUE(SequenceLoader(dataset(), spec(), 2, 7, 1, 1).next().semantic.empty());
  SequenceSpec s = spec();
  s.semantic = true;
  SequenceLoader loader(dataset(), s, 2, 7, 1, 1);
  const SequenceBatch b = loader.next();
  ASSERT_EQ(b.semantic.size(), 2u * 4 * 1 * 40 * 104);
  const Window w = b.windows[1];
  EpisodeReader r((fs::path(dataset()) / loader.manifest().episodes[w.episode].file).string());
  const std::vector<uint8_t> sem = r.frame("/cameras/front/semantic", w.start + 2 * 3);
  std::vector<uint8_t> want(40 * 104);
  modelSemantic(sem.data(), 320, 832, 40, 104, want.data());
  const uint8_t* got = &b.semantic[(4 + 3) * 40 * 104];
  std::vector<int> seen(kCameraClasses, 0);
  for (size_t i = 0; i < want.size(); ++i) {
    ASSERT_EQ(got[i], want[i]) << i;
    ASSERT_LT(got[i], kCameraClasses) << i;
    ++seen[got[i]];
  }
  // The road is in view, and the ego's own bonnet is a vehicle.
  EXPECT_GT(seen[1], 100);
  EXPECT_GT(seen[4], 0);
  EXPECT_GT(seen[0], 100);
  // The grouping: CARLA's ids to the seven camera classes.
  EXPECT_EQ(cameraClass(7), 1);   // road
  EXPECT_EQ(cameraClass(6), 2);   // road line
  EXPECT_EQ(cameraClass(8), 3);   // sidewalk
  EXPECT_EQ(cameraClass(10), 4);  // vehicle
  EXPECT_EQ(cameraClass(4), 5);   // pedestrian
  EXPECT_EQ(cameraClass(18), 6);  // traffic light
  EXPECT_EQ(cameraClass(1), 0);   // building
  EXPECT_EQ(cameraClass(13), 0);  // sky
  EXPECT_EQ(cameraClass(12), 0);  // traffic sign
  // Nearest pixels: 4 x 4 blocks of 2 x 2 to 2 x 2, one pixel of each block.
  const std::vector<uint8_t> blocks{10, 10, 7, 7, 10, 10, 7, 7, 6, 6, 13, 13, 6, 6, 13, 13};
  std::vector<uint8_t> half(4);
  modelSemantic(blocks.data(), 4, 4, 2, 2, half.data());
  EXPECT_EQ(half, (std::vector<uint8_t>{4, 1, 2, 0}));
}

// The geometry the lifting relies on, end to end from the renderer: each
// pixel of the batch's camera, moved out along its ray by its own depth with
// the batch's intrinsics and extrinsics and put in the BEV frame as
// world/bev.h does, lands on its own class in the frame's BEV label. Road
// pixels on road, and the other cars' pixels (farther ahead than the ego's
// bonnet, which the label leaves out) on a vehicle footprint: the visible
// faces of a car lie on its footprint's edge, hence a tolerance of 2 pixels
// (0.4 m), and 1 (0.2 m) for the road.
TEST(Sequences, PixelsLiftedByTheirDepthLandOnTheirClassInTheBevLabel) {
  SequenceSpec s = spec();
  s.depth = true;
  s.semantic = true;
  s.height = 80;  // the tiny preset's size: enough pixels of the other cars
  s.width = 208;
  SequenceLoader loader(dataset(), s, 8, 3, 1, 1);
  const SequenceBatch b = loader.next();
  const int H = b.H, W = b.W;
  struct Tally {
    int lifted = 0, landed = 0;
  };
  Tally road, vehicle;
  const auto near = [&](const uint8_t* bits, double row, double col, int cls, int tolerance) {
    const int r0 = static_cast<int>(std::lround(row)), c0 = static_cast<int>(std::lround(col));
    for (int r = r0 - tolerance; r <= r0 + tolerance; ++r)
      for (int c = c0 - tolerance; c <= c0 + tolerance; ++c)
        if (r >= 0 && r < kBevSize && c >= 0 && c < kBevSize && (bits[r * kBevSize + c] >> cls & 1))
          return true;
    return false;
  };
  for (int i = 0; i < b.B; ++i) {
    const float* K = &b.intrinsics[static_cast<size_t>(i) * 9];
    const float* E = &b.extrinsics[static_cast<size_t>(i) * 16];
    for (int t = 0; t < b.T; ++t) {
      const size_t frame = static_cast<size_t>(i) * b.T + t;
      const uint8_t* bits = &b.bev_bits[frame * kBevSize * kBevSize];
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
          const size_t p = frame * H * W + static_cast<size_t>(v) * W + u;
          const uint8_t cls = b.semantic[p];
          if (cls != 1 && cls != 4) continue;
          const double z = b.depth[p];
          // K = [fx 0 cx; 0 fy cy; 0 0 1], pixel centres at + 0.5.
          const double xc = (u + 0.5 - K[2]) / K[0] * z, yc = (v + 0.5 - K[5]) / K[4] * z;
          const double x = E[0] * xc + E[1] * yc + E[2] * z + E[3];
          const double y = E[4] * xc + E[5] * yc + E[6] * z + E[7];
          const BevPoint q = egoToBev({x, y});
          if (q.row < 0 || q.row > kBevSize - 1 || q.col < 0 || q.col > kBevSize - 1) continue;
          if (cls == 1) {
            ++road.lifted;
            road.landed += near(bits, q.row, q.col, kBevRoad, 1);
          } else if (x > 3) {
            ++vehicle.lifted;
            vehicle.landed += near(bits, q.row, q.col, kBevVehicle, 2);
          }
        }
    }
  }
  ASSERT_GT(road.lifted, 1000);
  EXPECT_GT(road.landed, 0.97 * road.lifted) << road.landed << " of " << road.lifted;
  ASSERT_GT(vehicle.lifted, 20);
  EXPECT_GT(vehicle.landed, 0.9 * vehicle.lifted) << vehicle.landed << " of " << vehicle.lifted;
}

TEST(Sequences, SameSeedSameBatchesWhateverTheThreads) {
  SequenceLoader a(dataset(), spec(), 2, 3, 1, 1), b(dataset(), spec(), 2, 3, 2, 4);
  for (int i = 0; i < 4; ++i) {
    const SequenceBatch x = a.next(), y = b.next();
    ASSERT_EQ(x.windows.size(), y.windows.size());
    for (size_t k = 0; k < x.windows.size(); ++k) {
      EXPECT_EQ(x.windows[k].episode, y.windows[k].episode);
      EXPECT_EQ(x.windows[k].start, y.windows[k].start);
    }
    EXPECT_EQ(x.image, y.image);
    EXPECT_EQ(x.offset, y.offset);
  }
}

// Data-parallel ranks: shard r of K reads the r-th slice of one loader's
// batch of K x B, and every shard keeps the same sampler state.
TEST(Sequences, ShardsSplitTheDoubledBatch) {
  SequenceLoader whole(dataset(), spec(), 6, 5, 1, 1);
  SequenceLoader s0(dataset(), spec(), 3, 5, 1, 2, 0, 2), s1(dataset(), spec(), 3, 5, 1, 2, 1, 2);
  for (int i = 0; i < 3; ++i) {
    const SequenceBatch w = whole.next(), a = s0.next(), b = s1.next();
    ASSERT_EQ(a.windows.size(), 3u);
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(a.windows[k].episode, w.windows[k].episode);
      EXPECT_EQ(a.windows[k].start, w.windows[k].start);
      EXPECT_EQ(b.windows[k].episode, w.windows[k + 3].episode);
      EXPECT_EQ(b.windows[k].start, w.windows[k + 3].start);
    }
    EXPECT_EQ(s0.state().cursor, whole.state().cursor);
    EXPECT_EQ(s1.state().epoch, whole.state().epoch);
  }
  EXPECT_THROW(SequenceLoader(dataset(), spec(), 3, 5, 1, 1, 2, 2), std::invalid_argument);
}

TEST(Sequences, ResumeContinuesWithTheNextBatch) {
  SequenceLoader a(dataset(), spec(), 5, 11);
  for (int i = 0; i < 12; ++i) a.next();  // past an epoch boundary (46 windows)
  const SequenceSampler::State s = a.state();
  EXPECT_EQ(s.epoch, 1u);
  const SequenceBatch want = a.next();
  SequenceLoader b(dataset(), spec(), 5, 11);
  b.restore(s);
  const SequenceBatch got = b.next();
  for (size_t k = 0; k < want.windows.size(); ++k) {
    EXPECT_EQ(want.windows[k].episode, got.windows[k].episode);
    EXPECT_EQ(want.windows[k].start, got.windows[k].start);
  }
  EXPECT_THROW(b.restore(s), std::logic_error);
}

TEST(Sequences, StandstillWindowsAreThinnedAndStartsKept) {
  const Manifest m = readManifest(dataset());
  const std::vector<EpisodeMotion> real = episodeMotion(dataset(), m);
  ASSERT_EQ(real.size(), 2u);
  ASSERT_EQ(real[0].speed.size(), 30u);
  ASSERT_EQ(real[0].acceleration.size(), 30u);
  // Episode 0 waits at rest, braking, but for one tick at 1 m/s (frame 12);
  // episode 1 drives.
  std::vector<EpisodeMotion> motion = {
      {std::vector<float>(30, 0.2f), std::vector<float>(30, -1.f)},
      {std::vector<float>(30, 5.0f), std::vector<float>(30, 0.3f)}};
  motion[0].speed[12] = 1.0f;
  SequenceSpec thin = spec();
  thin.standstill_keep = 0.3;
  SequenceSampler s(m, thin, 1, motion);
  // A window reads frames start .. start + 7: those with start in 5..12 see frame 12.
  EXPECT_EQ(s.standstillWindows(), 23u - 8u);
  EXPECT_LT(s.standstillKept(), s.standstillWindows());
  EXPECT_EQ(s.windows(), 23u + 8u + s.standstillKept());
  size_t moving = 0, kept_still = 0;
  for (size_t i = 0; i < s.windows(); ++i) {
    const Window w = s.next();
    if (w.episode == 1 || (w.start >= 5 && w.start <= 12))
      ++moving;
    else
      ++kept_still;
  }
  EXPECT_EQ(moving, 31u);
  EXPECT_EQ(kept_still, s.standstillKept());
  // The same choice for the same seed; every window with keep 1.
  EXPECT_EQ(SequenceSampler(m, thin, 1, motion).windows(), s.windows());
  EXPECT_EQ(SequenceSampler(m, spec(), 1, motion).windows(), 2u * 23u);
  // At rest with the expert saying go on one frame (frame 25, as a learner
  // stuck at rest would be labelled in a DAgger dataset): the windows that
  // read it (starts 18..22) are always kept.
  motion[0].acceleration[25] = 0.8f;
  SequenceSampler go(m, thin, 1, motion);
  EXPECT_EQ(go.standstillWindows(), 23u - 8u - 5u);
  size_t go_windows = 0;
  for (size_t i = 0; i < go.windows(); ++i) {
    const Window w = go.next();
    go_windows += w.episode == 0 && w.start >= 18 && w.start <= 22;
  }
  EXPECT_EQ(go_windows, 5u);
  // Without the speeds a thinning sampler cannot choose.
  EXPECT_THROW(SequenceSampler(m, thin, 1), std::logic_error);
  // The loader reads the speeds itself.
  SequenceLoader loader(dataset(), thin, 2, 3, 1, 1);
  EXPECT_LE(loader.windows(), 2u * 23u);
  EXPECT_EQ(
      loader.windows() + loader.sampler().standstillWindows() - loader.sampler().standstillKept(),
      2u * 23u);
}

TEST(Sequences, BadSettingsAreNamed) {
  SequenceSpec odd = spec();
  odd.frequency_hz = 3;
  try {
    SequenceLoader l(dataset(), odd, 2, 0);
    FAIL() << "3 Hz through a 10 Hz dataset was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frequency_hz"), std::string::npos);
  }
  SequenceSpec longer = spec();
  longer.length = 40;  // 79 frames: longer than any episode
  EXPECT_THROW(SequenceLoader(dataset(), longer, 2, 0), std::invalid_argument);
  EXPECT_THROW(SequenceLoader("/nonexistent/dataset", spec(), 2, 0), InputError);
}

}  // namespace
}  // namespace dt
