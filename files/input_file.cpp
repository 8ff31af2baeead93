#include "files/input_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace files {

std::ifstream open_input_file(const std::string& path, std::ios::openmode mode) {
  std::error_code ec;
  std::ifstream in;
  if (std::filesystem::is_regular_file(path, ec))
    in.open(path, mode | std::ios::in);
  else
    in.setstate(std::ios::failbit);
  return in;
}

std::string cannot_open_message(const std::string& path) {
  const int saved_errno = errno;
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  std::string why;
  if (!std::filesystem::exists(status))
    why = "no such file";
  else if (std::filesystem::is_directory(status))
    why = "a folder, not a file";
  else if (saved_errno != 0)
    why = std::strerror(saved_errno);
  else
    why = "not a regular file";
  return path + ": cannot open file (" + why + ")";
}

std::string read_input_file(const std::string& path, std::string& bytes) {
  std::ifstream in = open_input_file(path, std::ios::binary);
  if (!in) return cannot_open_message(path);
  std::stringstream ss;
  ss << in.rdbuf();
  bytes = ss.str();
  return "";
}

}  // namespace files
