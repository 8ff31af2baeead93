// The missing-op guard: every op of autograd/op_kind.h has a gradient-check case, and running
// that case really puts the op through gradcheck (its kind appears in a checked graph).
#include <doctest/doctest.h>

#include <map>

#include "tests/autograd/gradcheck.h"

using namespace ag;
using namespace ag::testing;

TEST_CASE("every autograd op has a passing gradient check") {
  std::map<std::string, std::function<void()>> cases(gradcheck_cases().begin(), gradcheck_cases().end());
  for (OpKind op : kAllOps) {
    const std::string name(op_name(op));
    INFO("op: ", name);
    auto it = cases.find(name);
    CHECK_MESSAGE(it != cases.end(), "op '", name, "' has no GRADCHECK_OP case");
    if (it == cases.end()) continue;
    ops_seen_by_gradcheck().clear();
    it->second();
    CHECK_MESSAGE(ops_seen_by_gradcheck().count(op) == 1, "the GRADCHECK_OP case of '", name,
                  "' never puts that op through gradcheck");
  }
  CHECK(cases.size() == std::size(kAllOps));  // no case for an op that does not exist
}
