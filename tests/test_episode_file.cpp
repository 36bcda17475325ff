// The HDF5 episode format: frames append, attributes, atomic rename,
// determinism, and clear errors on damaged files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "world/episode_file.h"
#include "world/util/input_error.h"

namespace dt {
namespace {

namespace fs = std::filesystem;

std::string bytesOf(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void writeSample(const std::string& path, bool finish = true, int deflate = 1) {
  fs::remove(path);
  EpisodeWriter w(path, deflate);
  w.attribute("town", std::string("Harbor"));
  w.attribute("hz", 10.0);
  w.attribute("schema_version", int64_t{kEpisodeSchemaVersion});
  const float K[9] = {500, 0, 416, 0, 500, 160, 0, 0, 1};
  w.constant("cameras/front/intrinsics", Dtype::F32, {3, 3}, K);
  for (int t = 0; t < 3; ++t) {
    std::vector<uint8_t> img(4 * 6 * 3);
    for (size_t i = 0; i < img.size(); ++i) img[i] = static_cast<uint8_t>(i * 7 + t);
    w.append("cameras/front/rgb", Dtype::U8, {4, 6, 3}, img.data());
    const float speed = 1.5f * t;
    w.append("speed", Dtype::F32, {}, &speed);
  }
  EXPECT_EQ(w.frames("speed"), 3u);
  EXPECT_TRUE(fs::exists(path + ".partial"));
  EXPECT_FALSE(fs::exists(path));
  if (finish) w.finish();
}

TEST(EpisodeFile, WritesFramesAndAttributesAndRenamesWhenWhole) {
  const std::string path = (fs::temp_directory_path() / "dt_episode_a.h5").string();
  fs::remove(path);
  writeSample(path);
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  EpisodeReader r(path);
  EXPECT_EQ(r.datasets(), (std::vector<std::string>{"/cameras/front/intrinsics",
                                                    "/cameras/front/rgb", "/speed"}));
  EXPECT_EQ(r.shape("/cameras/front/rgb"), (std::vector<size_t>{3, 4, 6, 3}));
  EXPECT_EQ(r.shape("/speed"), (std::vector<size_t>{3}));
  EXPECT_EQ(r.dtype("/speed"), Dtype::F32);
  EXPECT_EQ(r.dtype("/cameras/front/rgb"), Dtype::U8);
  const auto f2 = r.frame("/cameras/front/rgb", 2);
  ASSERT_EQ(f2.size(), 72u);
  EXPECT_EQ(f2[5], static_cast<uint8_t>(5 * 7 + 2));
  const auto sp = r.read("/speed");
  float s2;
  std::memcpy(&s2, sp.data() + 8, 4);
  EXPECT_FLOAT_EQ(s2, 3.0f);
  EXPECT_EQ(r.stringAttribute("town"), "Harbor");
  EXPECT_DOUBLE_EQ(r.numberAttribute("hz"), 10.0);
  EXPECT_DOUBLE_EQ(r.numberAttribute("schema_version"), kEpisodeSchemaVersion);
  EXPECT_THROW(r.frame("/speed", 3), std::out_of_range);
  EXPECT_THROW(r.shape("/nope"), std::runtime_error);
}

TEST(EpisodeFile, SameContentGivesTheSameBytes) {
  const std::string a = (fs::temp_directory_path() / "dt_episode_b1.h5").string(),
                    b = (fs::temp_directory_path() / "dt_episode_b2.h5").string();
  writeSample(a);
  writeSample(b);
  EXPECT_EQ(bytesOf(a), bytesOf(b));
}

TEST(EpisodeFile, AnUnfinishedWriterLeavesNothingAndDamageIsNamed) {
  const std::string path = (fs::temp_directory_path() / "dt_episode_c.h5").string();
  fs::remove(path);
  writeSample(path, false);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  writeSample(path);
  const std::string whole = bytesOf(path);
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(whole.data(), static_cast<std::streamsize>(whole.size() / 3));
  }
  try {
    EpisodeReader r(path);
    r.read("/cameras/front/rgb");
    FAIL() << "a truncated file read without error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(EpisodeWriter("/nonexistent-dir/x.h5"), std::runtime_error);
}

// Every dataset carries a Fletcher-32 checksum per chunk: one flipped byte in
// the stored images or in the camera intrinsics (a constant) fails its read,
// naming the file and the dataset, with compression off as well.
TEST(EpisodeFile, AFlippedByteIsFoundByItsChecksum) {
  const std::string path = (fs::temp_directory_path() / "dt_episode_sum.h5").string();
  writeSample(path, true, 0);
  const std::string whole = bytesOf(path);
  const auto flipAt = [&](const std::string& needle, const std::string& dataset) {
    const size_t at = whole.find(needle);
    ASSERT_NE(at, std::string::npos) << "the stored bytes of " << dataset;
    std::string bad = whole;
    bad[at + 1] = static_cast<char>(bad[at + 1] ^ 0x10);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bad;
    EpisodeReader r(path);
    try {
      r.read(dataset);
      FAIL() << "a flipped byte in " << dataset << " read without error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(dataset), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  // Frame 0's first pixels: bytes 0, 7, 14, 21, ... (i * 7 + t).
  std::string rgb;
  for (int i = 0; i < 8; ++i) rgb += static_cast<char>(i * 7);
  flipAt(rgb, "/cameras/front/rgb");
  // The intrinsics as stored: byte-shuffled (HDF5's shuffle filter), byte
  // b of every float, then byte b + 1.
  const float K[9] = {500, 0, 416, 0, 500, 160, 0, 0, 1};
  std::string shuffled;
  for (int b = 0; b < 4; ++b)
    for (const float& v : K) shuffled += reinterpret_cast<const char*>(&v)[b];
  flipAt(shuffled, "/cameras/front/intrinsics");
}

// Debian's HDF5 is thread-safe, where its error printing is set per thread:
// a damaged file read on another thread (the training loader's) must not
// print HDF5-DIAG stacks, only our one error.
TEST(EpisodeFile, DamageReadOnAnotherThreadPrintsNoLibraryStack) {
  const std::string path = (fs::temp_directory_path() / "dt_episode_thread.h5").string();
  writeSample(path);
  const std::string whole = bytesOf(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << whole.substr(0, whole.size() / 2);
  testing::internal::CaptureStderr();
  std::string error;
  std::thread t([&] {
    try {
      EpisodeReader r(path);
      r.read("/cameras/front/rgb");
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
  });
  t.join();
  const std::string printed = testing::internal::GetCapturedStderr();
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_EQ(printed.find("HDF5-DIAG"), std::string::npos) << printed;
}

// A file HDF5 opens may still hold what our writer never writes: attributes
// of many values or of variable-length strings, 64-bit integers. Each is bad
// input, named; none may be read into a buffer sized for one value (the old
// reader wrote ten doubles into one).
TEST(EpisodeFile, ForeignAttributesAndTypesAreBadInputNotOverruns) {
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null"), 0)
      << "python3-h5py is missing: run scripts/setup.sh";
  const std::string path = (fs::temp_directory_path() / "dt_episode_foreign.h5").string();
  writeSample(path);
  const std::string cmd = "/usr/bin/python3 -c \"import h5py, numpy as np; f = h5py.File('" + path +
                          "', 'r+'); f.attrs['hz'] = np.arange(10.0); "
                          "f.attrs.create('town', np.array([b'Harbor'] * 100, dtype='S8')); "
                          "f.attrs['rig'] = h5py.Empty('f8'); "
                          "f.attrs.create('planner', 'rrtconnect', dtype=h5py.string_dtype()); "
                          "f['wide'] = np.arange(6, dtype=np.int64); f.close()\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EpisodeReader r(path);
  auto expectBad = [](auto&& read, const std::string& what) {
    try {
      read();
      ADD_FAILURE() << what << " was read";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectBad([&] { return r.numberAttribute("hz"); }, "attribute hz: not a number");
  expectBad([&] { return r.stringAttribute("town"); }, "attribute town: not a string");
  expectBad([&] { return r.stringAttribute("rig"); }, "attribute rig: not a string");
  expectBad([&] { return r.stringAttribute("planner"); }, "attribute planner: not a string");
  expectBad([&] { return r.read("/wide"); }, "dataset /wide: element type is not one of");
  expectBad([&] { return r.shape("/nope"); }, "no dataset /nope");
  // What the writer wrote still reads.
  EXPECT_EQ(r.shape("/cameras/front/rgb"), (std::vector<size_t>{3, 4, 6, 3}));
  EXPECT_EQ(r.numberAttribute("schema_version"), kEpisodeSchemaVersion);
}

TEST(EpisodeFile, PythonH5pyReadsIt) {
  // Debian's python3-h5py is for the system interpreter (scripts/setup.sh installs it).
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null"), 0)
      << "python3-h5py is missing: run scripts/setup.sh";
  const std::string path = (fs::temp_directory_path() / "dt_episode_d.h5").string();
  writeSample(path);
  const std::string cmd =
      "/usr/bin/python3 -c \"import h5py; f = h5py.File('" + path +
      "', 'r'); assert f['cameras/front/rgb'].shape == (3, 4, 6, 3); "
      "assert abs(f['speed'][2] - 3.0) < 1e-6; assert f.attrs['town'] == b'Harbor' or "
      "f.attrs['town'] == 'Harbor'\"";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

}  // namespace
}  // namespace dt
