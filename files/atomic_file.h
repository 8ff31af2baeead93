// Writing a whole file so that it is either there complete or not at all: the bytes go to a
// temporary file in the same folder, which is flushed and then renamed over the target. A failed
// write (a full disk, an unwritable folder) leaves the target as it was and no temporary file.
#pragma once

#include <string>
#include <string_view>

namespace files {

// Returns "" or an error naming the file and the cause (strerror).
std::string write_file_atomically(const std::string& path, std::string_view bytes);

}  // namespace files
