#pragma once
// Command-line flags: "--name value" pairs and "--flag" booleans, and positional arguments where
// a command or tool takes them, with errors that name the flag or the argument.

#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "autograd/check.h"

namespace meshret::cli {

// A bad command line (an unknown flag, a missing or malformed value, an argument too many):
// what Args throws, and what run_tool turns into exit code 2.
struct UsageError : ag::Error {
  using ag::Error::Error;
};

template <typename... Parts>
[[noreturn]] void usage_fail(const Parts&... parts) {
  throw UsageError(ag::str_cat(parts...));
}

// `text` as a whole integer or number, else a UsageError "WHAT needs an integer (a number), got 'TEXT'".
long long parse_integer(const std::string& text, const std::string& what);
double parse_number(const std::string& text, const std::string& what);

class Args {
 public:
  static constexpr int kAnyNumber = -1;
  // argv[first..argc) holds the flags; `booleans` are the flags that take no value. Up to
  // `positionals` arguments that are not flags (kAnyNumber: any number) may stand among them,
  // kept in order; a flag's value is the argument after it, even when it starts with '-'.
  Args(int argc, char** argv, int first, const std::set<std::string>& known, const std::set<std::string>& booleans,
       int positionals = 0);
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const;
  std::string required(const std::string& name) const;  // fails naming the flag when absent
  long long integer(const std::string& name, long long fallback) const;
  // An integer in [lo, hi]; fails naming the flag and the range otherwise.
  long long integer_in(const std::string& name, long long fallback, long long lo, long long hi) const;
  double number(const std::string& name, double fallback) const;
  // "a,b,c" as {a, b, c} (empty items dropped); empty when the flag is absent.
  std::vector<std::string> list(const std::string& name) const;
  bool help() const { return help_; }
  const std::map<std::string, std::string>& values() const { return values_; }  // every flag given
  const std::vector<std::string>& positional() const { return positional_; }    // in the order given

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
  bool help_ = false;
};

// A developer program's main (tools/): runs `body` and returns its exit code; an exception prints
// "NAME: message" on stderr and gives 2 for a UsageError (a bad command line), 1 for any other.
int run_tool(const char* name, const std::function<int()>& body);

}  // namespace meshret::cli
