// Files are never left half-written under their final name: write X.partial,
// then rename. Throws std::runtime_error naming the file on any failure.
#pragma once

#include <memory>
#include <string>
#include <string_view>

namespace dt {

void writeFileAtomic(const std::string& path, std::string_view bytes);

// The whole file; throws InputError naming it when it cannot be read.
std::string readFile(const std::string& path);

// Appends `line` and a newline in one write (a journal of finished work: a
// process killed mid-line leaves at most its last line incomplete).
void appendLine(const std::string& path, std::string_view line);

// Output paths checked before any work, so that a long job never fails at
// its end for want of a place to write: `dir` made (with its parents), a
// file's folder made and the file itself not a folder. Throw InputError
// naming `flag` and what is in the way. With create false the folder is
// only checked (no file where it or a parent should be).
void prepareOutputDir(const std::string& dir, const std::string& flag, bool create = true);
void prepareOutputFile(const std::string& path, const std::string& flag);

// An advisory lock (flock) on `path`, made if missing, that processes on
// this machine share work by: held until destroyed. The file keeps the
// holder's pid for messages. Released by the kernel when its process dies,
// so a killed holder never blocks the next run.
class FileLock {
 public:
  // Null when another process holds it.
  static std::unique_ptr<FileLock> tryLock(const std::string& path);
  // Waits for it.
  static std::unique_ptr<FileLock> lock(const std::string& path);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  // Releases it and removes the file (safe for others when whatever it
  // guarded is complete and visible before the release).
  void releaseAndRemove();

 private:
  FileLock(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_;
  std::string path_;
};

}  // namespace dt
