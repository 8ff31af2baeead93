#include "files/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace files {

std::string write_file_atomically(const std::string& path, std::string_view bytes) {
  // The process id keeps two writers of the same target from sharing a temporary file.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return path + ": cannot create " + tmp + " (" + std::strerror(errno) + ")";
  // fsync before the rename: otherwise a crash soon after can leave the new name on an empty file.
  const bool written =
      std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    std::remove(tmp.c_str());
    return path + ": writing failed (" + std::strerror(written ? errno : write_errno) + ")";
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int rename_errno = errno;
    std::remove(tmp.c_str());
    return path + ": cannot rename " + tmp + " into place (" + std::strerror(rename_errno) + ")";
  }
  return "";
}

}  // namespace files
