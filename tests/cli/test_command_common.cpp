// What the commands share: the rate that retarget reports.
#include <doctest/doctest.h>

#include "cli/command_common.h"

using meshret::cli::frame_rate;

TEST_CASE("frame_rate: one decimal below 100 frames/s, whole frames above, never an exponent") {
  CHECK(frame_rate(494, 8.75) == "56.5 frames/s");
  CHECK(frame_rate(494, 0.4) == "1235 frames/s");
  CHECK(frame_rate(30000000, 1.0) == "30000000 frames/s");
  CHECK(frame_rate(494, 0.005) == "in under 0.01 s");  // plain Copy: too quick to time
}
