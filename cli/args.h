#pragma once
// Command-line flags: "--name value" pairs and "--flag" booleans, with errors that name the flag.

#include <map>
#include <set>
#include <string>
#include <vector>

namespace meshret::cli {

class Args {
 public:
  // argv[first..argc) holds the flags; `booleans` are the flags that take no value.
  Args(int argc, char** argv, int first, const std::set<std::string>& known, const std::set<std::string>& booleans);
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

 private:
  std::map<std::string, std::string> values_;
  bool help_ = false;
};

}  // namespace meshret::cli
