// Shared by learning/'s tests that drive the dreamtown binary: a bash
// command line's exit status (-1 when it did not exit normally).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <string>

namespace dt::test {

inline int sh(const std::string& cmd) {
  const int rc = std::system(("bash -c '" + cmd + "'").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace dt::test
