// Opening a file to read, the same way in every loader: a folder is refused like a missing file
// (std::ifstream would open it and read it as empty), and the error names the reason: "PATH:
// cannot open file (no such file)", "(a folder, not a file)" or the system's own.
#pragma once

#include <fstream>
#include <string>

namespace files {

// A stream on PATH; failed (`!in`) when PATH is not a regular file or cannot be opened.
std::ifstream open_input_file(const std::string& path, std::ios::openmode mode = std::ios::in);

// The message for a path that could not be opened for reading. Call it right after the failure:
// it reads the file system (and errno) to tell the cases apart.
std::string cannot_open_message(const std::string& path);

// The whole file into `bytes`; returns "" or the message of cannot_open_message.
std::string read_input_file(const std::string& path, std::string& bytes);

}  // namespace files
