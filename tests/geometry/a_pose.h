// A T-posed test character turned into an A-posed one: its arms lowered by skinning, and that
// pose made its rest pose (for the A-pose conversion tests; geo::pose_into_rest).
#pragma once

#include "geometry/character.h"

namespace geo_test {

// The upper arms are turned down by `degrees` about the forward axis. Returns the finalised
// character; `error` (if given) gets finalize_character's message.
inline geo::Character a_posed(const geo::Character& t, double degrees, std::string* error = nullptr) {
  geo::Character c = t;
  const std::string e = geo::pose_into_rest(c, geo::arms_lowered(degrees));
  if (error) *error = e;
  return c;
}

}  // namespace geo_test
