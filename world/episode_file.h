// The episode recording format: one HDF5 file per episode, every per-tick
// quantity a dataset whose first axis is the tick, deflate-compressed, images
// one frame per chunk (small per-tick values share chunks), with the
// episode's settings as root attributes.
// Written to PATH.partial and renamed to PATH by finish(), so a file under its
// final name is always whole. Object timestamps are off, so identical episodes
// give identical bytes. Readable with h5py (layout in the README).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace dt {

constexpr int kEpisodeSchemaVersion = 2;  // 2: usable frames, dropped, discarded

// Element types a dataset may hold.
enum class Dtype { U8, U16, U32, I32, F32, F64 };
size_t dtypeSize(Dtype t);

class EpisodeWriter {
 public:
  // Creates PATH.partial (an existing one is replaced). Throws std::runtime_error
  // naming the path on an I/O error.
  explicit EpisodeWriter(const std::string& path, int deflate_level = 1);
  ~EpisodeWriter();  // an unfinished file is removed
  EpisodeWriter(const EpisodeWriter&) = delete;
  EpisodeWriter& operator=(const EpisodeWriter&) = delete;

  void attribute(const std::string& name, const std::string& value);
  void attribute(const std::string& name, double value);
  void attribute(const std::string& name, int64_t value);
  // Appends one frame to dataset `name` (created on first use with these frame
  // dimensions; later frames must match). `data` holds product(frame) elements.
  void append(const std::string& name, Dtype type, const std::vector<size_t>& frame,
              const void* data);
  // A dataset written once (not per tick), e.g. camera intrinsics.
  void constant(const std::string& name, Dtype type, const std::vector<size_t>& dims,
                const void* data);
  // Closes the file and renames PATH.partial to PATH.
  void finish();
  size_t frames(const std::string& name) const;

 private:
  struct Impl;
  Impl* impl_;
};

// Reads what EpisodeWriter wrote (the format's tests and `dataset verify`).
class EpisodeReader {
 public:
  explicit EpisodeReader(const std::string& path);  // throws naming the path
  ~EpisodeReader();
  EpisodeReader(const EpisodeReader&) = delete;
  EpisodeReader& operator=(const EpisodeReader&) = delete;

  std::vector<std::string> datasets() const;  // full paths, sorted
  std::vector<size_t> shape(const std::string& name) const;
  Dtype dtype(const std::string& name) const;
  // Every element of the dataset as bytes of dtype(name), row-major.
  std::vector<uint8_t> read(const std::string& name) const;
  // One frame (index along the first axis).
  std::vector<uint8_t> frame(const std::string& name, size_t index) const;
  // Frames [first, first + count), contiguous (one read: faster than frame by frame).
  std::vector<uint8_t> frames(const std::string& name, size_t first, size_t count) const;
  std::string stringAttribute(const std::string& name) const;
  double numberAttribute(const std::string& name) const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace dt
