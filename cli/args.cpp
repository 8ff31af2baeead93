#include "cli/args.h"

#include <sstream>

#include "autograd/check.h"

namespace meshret::cli {

Args::Args(int argc, char** argv, int first, const std::set<std::string>& known,
           const std::set<std::string>& booleans) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    AG_CHECK(a.rfind("--", 0) == 0, "unexpected argument '", a, "' (flags start with --; see --help)");
    const std::string name = a.substr(2);
    AG_CHECK(known.count(name) || booleans.count(name), "unknown flag --", name, " (see --help)");
    if (booleans.count(name)) {
      values_[name] = "1";
      continue;
    }
    AG_CHECK(i + 1 < argc, "flag --", name, " needs a value");
    values_[name] = argv[++i];
  }
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Args::required(const std::string& name) const {
  AG_CHECK(has(name), "missing --", name, " (see --help)");
  return get(name);
}

long long Args::integer(const std::string& name, long long fallback) const {
  if (!has(name)) return fallback;
  try {
    size_t used = 0;
    const long long v = std::stoll(get(name), &used);
    if (used == get(name).size()) return v;
  } catch (const std::exception&) {
  }
  ag::fail("--", name, " needs an integer, got '", get(name), "'");
}

long long Args::integer_in(const std::string& name, long long fallback, long long lo, long long hi) const {
  const long long v = integer(name, fallback);
  AG_CHECK(!has(name) || (v >= lo && v <= hi), "--", name, " takes a whole number in ", lo, "..", hi, ", not '",
           get(name), "'");
  return v;
}

double Args::number(const std::string& name, double fallback) const {
  if (!has(name)) return fallback;
  try {
    size_t used = 0;
    const double v = std::stod(get(name), &used);
    if (used == get(name).size()) return v;
  } catch (const std::exception&) {
  }
  ag::fail("--", name, " needs a number, got '", get(name), "'");
}

std::vector<std::string> Args::list(const std::string& name) const {
  std::vector<std::string> items;
  std::stringstream in(get(name));
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) items.push_back(item);
  return items;
}

}  // namespace meshret::cli
