#pragma once
// Always-on checks for misuse (shapes, indices, arguments): they throw ag::Error with a message
// that names the op and the offending values. Debug-only asserts inside hot loops use assert().

#include <sstream>
#include <stdexcept>
#include <string>

namespace ag {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Concatenates its arguments with operator<< into one message.
template <typename... Args>
std::string str_cat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}

template <typename... Args>
[[noreturn]] void fail(const Args&... args) {
  throw Error(str_cat(args...));
}

}  // namespace ag

// AG_CHECK(cond, "op: ", a, " and ", b) throws ag::Error with the message when cond is false.
#define AG_CHECK(cond, ...)               \
  do {                                    \
    if (!(cond)) ::ag::fail(__VA_ARGS__); \
  } while (0)
