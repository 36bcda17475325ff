// Files are never left half-written under their final name: write X.partial,
// then rename. Throws std::runtime_error naming the file on any failure.
#pragma once

#include <string>
#include <string_view>

namespace dt {

void writeFileAtomic(const std::string& path, std::string_view bytes);

}  // namespace dt
