// The one command-line parser (cli/args.h): flags, booleans and positional arguments in the order
// given, and the errors for a bad command line, each naming the flag or the argument; run_tool's
// exit codes (2 for a bad command line, 1 for any other error).
#include <doctest/doctest.h>

#include <functional>
#include <string>
#include <vector>

#include "cli/args.h"

using meshret::cli::Args;
using meshret::cli::UsageError;

namespace {

// argv for Args: "prog" followed by `words`.
struct Argv {
  explicit Argv(std::vector<std::string> words) : words_(std::move(words)) {
    words_.insert(words_.begin(), "prog");
    for (std::string& w : words_) pointers_.push_back(w.data());
  }
  int argc() const { return int(pointers_.size()); }
  char** argv() { return pointers_.data(); }

 private:
  std::vector<std::string> words_;
  std::vector<char*> pointers_;
};

// The message of the UsageError `f` throws, or "(no usage error)".
std::string usage_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(no usage error)";
}

}  // namespace

TEST_CASE("Args: positional arguments are kept in order wherever they stand among the flags") {
  Argv a({"first", "--tol", "-1", "second", "--json", "third", "--prefix", "model."});
  const Args args(a.argc(), a.argv(), 1, {"tol", "prefix"}, {"json"}, Args::kAnyNumber);
  CHECK(args.positional() == std::vector<std::string>{"first", "second", "third"});
  CHECK(args.number("tol", 0) == -1);  // a negative value after a flag is its value, not a flag
  CHECK(args.get("prefix") == "model.");
  CHECK(args.has("json"));
  CHECK_FALSE(args.help());

  Argv b({"--mesh", "m.glb", "clip.bvh", "0", "12"});
  const Args exact(b.argc(), b.argv(), 1, {"mesh"}, {}, 3);
  CHECK(exact.positional() == std::vector<std::string>{"clip.bvh", "0", "12"});
  CHECK(exact.get("mesh") == "m.glb");

  Argv c({"--tol", "1e-3"});
  CHECK(Args(c.argc(), c.argv(), 1, {"tol"}, {}, 2).positional().empty());
}

TEST_CASE("Args: more positional arguments than allowed are refused, naming the argument and the number") {
  Argv a({"A.ckpt", "--tol", "1", "B.ckpt", "C.ckpt"});
  const std::string two = usage_error([&] { Args(a.argc(), a.argv(), 1, {"tol"}, {}, 2); });
  CHECK(two == "unexpected argument 'C.ckpt' (at most 2 arguments besides the flags, which start with --; see --help)");
  Argv b({"data", "more"});
  CHECK(usage_error([&] { Args(b.argc(), b.argv(), 1, {}, {}, 1); }) ==
        "unexpected argument 'more' (at most 1 argument besides the flags, which start with --; see --help)");
  // None allowed (every command of the meshret program): the message as it always was.
  Argv c({"--out", "x", "stray"});
  CHECK(usage_error([&] { Args(c.argc(), c.argv(), 1, {"out"}, {}); }) ==
        "unexpected argument 'stray' (flags start with --; see --help)");
}

TEST_CASE("Args: an unknown flag and a flag without its value are refused, naming the flag") {
  Argv a({"--prefix", "model.", "--frobnicate", "1"});
  CHECK(usage_error([&] { Args(a.argc(), a.argv(), 1, {"prefix"}, {"json"}, Args::kAnyNumber); }) ==
        "unknown flag --frobnicate (see --help)");
  Argv b({"A", "--tol"});
  CHECK(usage_error([&] { Args(b.argc(), b.argv(), 1, {"tol"}, {}, 2); }) == "flag --tol needs a value");
  // A boolean takes no value: what follows it is the next argument.
  Argv c({"--json", "x"});
  CHECK(usage_error([&] { Args(c.argc(), c.argv(), 1, {}, {"json"}); }) ==
        "unexpected argument 'x' (flags start with --; see --help)");
  Argv d({"--help", "A"});
  CHECK(Args(d.argc(), d.argv(), 1, {}, {}, 1).help());
  Argv e({});
  CHECK(usage_error([&] { Args(e.argc(), e.argv(), 1, {"data"}, {}).required("data"); }) ==
        "missing --data (see --help)");
}

TEST_CASE("Args: integers and numbers, and their errors naming the flag") {
  Argv a({"--steps", "12", "--tol", "2.5e-3", "--bad-int", "12x", "--bad-number", "abc", "--fraction", "1.5"});
  const Args args(a.argc(), a.argv(), 1, {"steps", "tol", "bad-int", "bad-number", "fraction"}, {});
  CHECK(args.integer("steps", 0) == 12);
  CHECK(args.integer("absent", 7) == 7);
  CHECK(args.number("tol", 0) == doctest::Approx(2.5e-3));
  CHECK(args.number("absent", 0.25) == 0.25);
  CHECK(usage_error([&] { args.integer("bad-int", 0); }) == "--bad-int needs an integer, got '12x'");
  CHECK(usage_error([&] { args.integer("fraction", 0); }) == "--fraction needs an integer, got '1.5'");
  CHECK(usage_error([&] { args.number("bad-number", 0); }) == "--bad-number needs a number, got 'abc'");
  CHECK(meshret::cli::parse_integer("-3", "a frame") == -3);
  CHECK(usage_error([&] { meshret::cli::parse_integer("three", "a frame"); }) ==
        "a frame needs an integer, got 'three'");
}

TEST_CASE("Args: integer_in refuses a value outside its range, naming the flag and the range") {
  Argv a({"--triangles", "12", "--clips", "4"});
  const Args args(a.argc(), a.argv(), 1, {"triangles", "clips"}, {});
  CHECK(usage_error([&] { args.integer_in("triangles", 6000, 3000, 15000); }) ==
        "--triangles takes a whole number in 3000..15000, not '12'");
  CHECK(args.integer_in("clips", 1, 1, 4) == 4);
  CHECK(usage_error([&] { args.integer_in("clips", 1, 1, 3); }) == "--clips takes a whole number in 1..3, not '4'");
  CHECK(args.integer_in("absent", 6000, 3000, 15000) == 6000);
}

TEST_CASE("Args: run_tool gives the body's exit code, 2 for a bad command line and 1 for another error") {
  CHECK(meshret::cli::run_tool("test", [] { return 0; }) == 0);
  CHECK(meshret::cli::run_tool("test", [] { return 3; }) == 3);
  Argv a({"--frobnicate"});
  CHECK(meshret::cli::run_tool("test", [&] { return int(Args(a.argc(), a.argv(), 1, {}, {}).help()); }) == 2);
  CHECK(meshret::cli::run_tool("test", []() -> int { meshret::cli::usage_fail("bad"); }) == 2);
  CHECK(meshret::cli::run_tool("test", []() -> int { ag::fail("no such file"); }) == 1);
}
