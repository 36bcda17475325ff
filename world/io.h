// Files are never left half-written under their final name: write X.partial,
// then rename. Throws std::runtime_error naming the file on any failure.
#pragma once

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

}  // namespace dt
