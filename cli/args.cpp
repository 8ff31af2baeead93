#include "cli/args.h"

#include <cstdio>
#include <exception>
#include <sstream>

namespace meshret::cli {

long long parse_integer(const std::string& text, const std::string& what) {
  try {
    size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  usage_fail(what, " needs an integer, got '", text, "'");
}

double parse_number(const std::string& text, const std::string& what) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  usage_fail(what, " needs a number, got '", text, "'");
}

Args::Args(int argc, char** argv, int first, const std::set<std::string>& known,
           const std::set<std::string>& booleans, int positionals) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) {
      if (positionals == kAnyNumber || int(positional_.size()) < positionals) {
        positional_.push_back(a);
        continue;
      }
      if (positionals == 0) usage_fail("unexpected argument '", a, "' (flags start with --; see --help)");
      usage_fail("unexpected argument '", a, "' (at most ", positionals, positionals == 1 ? " argument" : " arguments",
                 " besides the flags, which start with --; see --help)");
    }
    const std::string name = a.substr(2);
    if (!known.count(name) && !booleans.count(name)) usage_fail("unknown flag --", name, " (see --help)");
    if (booleans.count(name)) {
      values_[name].assign(1, '1');  // not = "1": GCC 12 warns falsely (-Wrestrict) on that assignment
      continue;
    }
    if (i + 1 >= argc) usage_fail("flag --", name, " needs a value");
    values_[name] = argv[++i];
  }
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::string Args::required(const std::string& name) const {
  if (!has(name)) usage_fail("missing --", name, " (see --help)");
  return get(name);
}

long long Args::integer(const std::string& name, long long fallback) const {
  return has(name) ? parse_integer(get(name), "--" + name) : fallback;
}

long long Args::integer_in(const std::string& name, long long fallback, long long lo, long long hi) const {
  const long long v = integer(name, fallback);
  if (has(name) && (v < lo || v > hi))
    usage_fail("--", name, " takes a whole number in ", lo, "..", hi, ", not '", get(name), "'");
  return v;
}

double Args::number(const std::string& name, double fallback) const {
  return has(name) ? parse_number(get(name), "--" + name) : fallback;
}

std::vector<std::string> Args::list(const std::string& name) const {
  std::vector<std::string> items;
  std::stringstream in(get(name));
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) items.push_back(item);
  return items;
}

int run_tool(const char* name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace meshret::cli
