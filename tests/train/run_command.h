#pragma once
// Runs one of the program's commands in-process, as a test would type it.

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace meshret_test {

// Runs `command` with argv, returning its exit code; what it printed on stdout goes to `out`.
inline int run(int (*command)(int, char**), std::vector<std::string> args, std::string& out) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  std::ostringstream captured;
  std::streambuf* old = std::cout.rdbuf(captured.rdbuf());
  const int rc = command(int(argv.size()), argv.data());
  std::cout.rdbuf(old);
  out = captured.str();
  return rc;
}

}  // namespace meshret_test
