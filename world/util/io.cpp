#include "world/util/io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "world/util/input_error.h"

namespace dt {

void writeFileAtomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".partial";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + tmp + ": " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error("write failed for " + tmp + ": " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + std::strerror(err));
  }
}

std::string readFile(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw InputError(path + ": is a folder, not a file");
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError("cannot read " + path + ": " + std::strerror(errno));
  std::string text;
  char buf[65536];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  const bool bad = std::ferror(f);
  std::fclose(f);
  if (bad) throw InputError("cannot read " + path + ": read error");
  return text;
}

void appendLine(const std::string& path, std::string_view line) {
  std::string bytes(line);
  bytes += '\n';
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot append to " + path + ": " + std::strerror(errno));
  const ssize_t n = ::write(fd, bytes.data(), bytes.size());
  const int err = errno;
  ::close(fd);
  if (n != static_cast<ssize_t>(bytes.size()))
    throw std::runtime_error("append failed for " + path + ": " +
                             (n < 0 ? std::strerror(err) : "short write"));
}

namespace {

int openLockFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open lock " + path + ": " + std::strerror(errno));
  return fd;
}

// The holder's pid in the file, for a person looking (best effort).
void writePid(int fd) {
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0) return;
  if (::pwrite(fd, pid.data(), pid.size(), 0) < 0) return;
}

}  // namespace

std::unique_ptr<FileLock> FileLock::tryLock(const std::string& path) {
  const int fd = openLockFile(path);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return nullptr;
  }
  writePid(fd);
  return std::unique_ptr<FileLock>(new FileLock(fd, path));
}

std::unique_ptr<FileLock> FileLock::lock(const std::string& path) {
  const int fd = openLockFile(path);
  while (::flock(fd, LOCK_EX) != 0)
    if (errno != EINTR) {
      const int err = errno;
      ::close(fd);
      throw std::runtime_error("cannot lock " + path + ": " + std::strerror(err));
    }
  writePid(fd);
  return std::unique_ptr<FileLock>(new FileLock(fd, path));
}

void FileLock::releaseAndRemove() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());
  ::close(fd_);
  fd_ = -1;
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);
}

namespace {

// What stops `dir` being a folder: the first of it and its parents that is
// something else, or the error that creating it gives.
void makeDir(const std::filesystem::path& dir, const std::string& flag, const std::string& given,
             bool create = true) {
  namespace fs = std::filesystem;
  if (dir.empty()) return;
  for (fs::path p = dir; !p.empty() && p != p.root_path(); p = p.parent_path()) {
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (fs::exists(st) && !fs::is_directory(st))
      throw InputError(flag + " " + given + ": " + p.string() +
                       " is a file, not a folder; give a path in a folder");
  }
  if (!create) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(flag + " " + given + ": cannot create " + dir.string() + ": " + ec.message());
}

}  // namespace

void prepareOutputDir(const std::string& dir, const std::string& flag, bool create) {
  makeDir(std::filesystem::path(dir), flag, dir, create);
}

void prepareOutputFile(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  if (fs::is_directory(path))
    throw InputError(flag + " " + path + ": is a folder; give a file name");
  makeDir(fs::path(path).parent_path(), flag, path);
}

}  // namespace dt
