#include "cli/command_common.h"

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>
#include <vector>

namespace meshret::cli {

// The refinement's flags, shared by retarget and eval.
const char* kRefineHelp = R"(refinement (meshret/refine.h): per 30-frame window, Adam on per-frame axis-angle residuals of the
21 non-root joints, keeping the source's contacts (pairs within a tenth of a limb diameter, pulled
in only where the start or Copy is within --contact-gate limb diameters) and pushing the arms out of the
torso and head; interaction targets that ask for penetration are replaced by surface contacts.
  --refine N              Adam steps per window (0: no refinement; retarget's default 20,
                          eval's 0)
  --refine-lr X           step size in radians (default 0.02)
  --leg-step X            the legs' step, a fraction of --refine-lr (default 0.1: a full step
                          at the hip jitters the feet by more than Copy's feet slide)
  --refine-weights W      dmi,contact,penetration,ee,pose,spine,size,smooth,feet
                          (default 1,40,40,1,5,100,100,20,10); feet: where the source's foot
                          is planted, the target's held still and on the floor (the root may
                          then move vertically); 0 turns a term off
  --contact-gate X        in target limb diameters (default 8)
  --dmi-band X            the direction term keeps the pairs nearer than X source limb
                          diameters in the source (default 1)
  --foot-speed X          in the feet term, a planted foot's squared slide per frame weighs X
                          times its squared height above the floor (default 10)
  --foot-below X          ... and a foot's squared depth below the floor X times (default 10)
  --model-cap X           the model's windows are moved toward Copy's until their root-relative
                          MSE against Copy (squared target heights) is at most X (default
                          8.6e-5, the default refinement's own shift on the validation split;
                          0: off)
  --refine-guard 0|1      1 (default): a window whose penetration metric ends more than
                          --guard-tolerance points (default 0.25) plus --guard-relative x p
                          (default 0.25) above p, its start's or Copy's if larger, is refined
                          again with the dmi and contact weights scaled by each of
                          --guard-scales in turn (default 0.25,0), and kept as it started if
                          none helps; 0: no guard
)";

const std::set<std::string> kRefineFlags{"refine",     "refine-lr",  "refine-weights", "contact-gate", "dmi-band",
                                          "foot-speed", "foot-below", "leg-step",       "refine-guard", "guard-scales", "guard-tolerance", "guard-relative", "model-cap"};

std::set<std::string> with_refine_flags(std::set<std::string> flags) {
  flags.insert(kRefineFlags.begin(), kRefineFlags.end());
  return flags;
}

// The refinement's settings from the flags (iterations from --refine, `fallback` without it).
RetargetOptions retarget_options(const Args& args, int fallback) {
  RetargetOptions o;
  o.refine = int(args.integer("refine", fallback));
  AG_CHECK(o.refine >= 0, "--refine wants a number of steps, 0 or more, not ", o.refine);
  RefineOptions& r = o.refine_options;
  r.lr = args.number("refine-lr", r.lr);
  AG_CHECK(r.lr > 0, "--refine-lr must be positive, got ", r.lr);
  const auto at_least_zero = [&](const char* flag, double& value) {
    value = args.number(flag, value);
    AG_CHECK(value >= 0, "--", flag, " must be 0 or more, got ", value);
  };
  at_least_zero("contact-gate", r.contact_gate);
  at_least_zero("dmi-band", r.dmi_band);
  at_least_zero("foot-below", r.foot_below);
  at_least_zero("foot-speed", r.foot_speed);
  const long long guard = args.integer("refine-guard", o.guard ? 1 : 0);
  AG_CHECK(guard == 0 || guard == 1, "--refine-guard must be 0 or 1, got ", guard);
  o.guard = guard == 1;
  o.model_shift_cap = args.number("model-cap", o.model_shift_cap);
  AG_CHECK(o.model_shift_cap >= 0, "--model-cap must be 0 or more, got ", o.model_shift_cap);
  o.guard_tolerance = args.number("guard-tolerance", o.guard_tolerance);
  o.guard_relative = args.number("guard-relative", o.guard_relative);
  AG_CHECK(o.guard_relative >= 0, "--guard-relative must be 0 or more, got ", o.guard_relative);
  if (args.has("guard-scales")) {
    o.guard_interaction_scales.clear();
    for (const std::string& item : args.list("guard-scales")) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      AG_CHECK(*end == 0 && x >= 0 && x < 1, "--guard-scales wants factors in [0, 1) such as 0.25,0, not '", item, "'");
      o.guard_interaction_scales.push_back(x);
    }
  }
  r.leg_step = args.number("leg-step", r.leg_step);
  AG_CHECK(r.leg_step > 0, "--leg-step must be positive, got ", r.leg_step);
  if (args.has("refine-weights")) {
    RefineWeights& w = r.weights;
    const std::string text = args.get("refine-weights");
    std::vector<double> read;
    std::stringstream in(text);
    bool ok = true;
    for (std::string item; std::getline(in, item, ',');) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      ok = ok && !item.empty() && *end == 0 && x >= 0 && std::isfinite(x);
      read.push_back(x);
    }
    AG_CHECK(ok && read.size() == RefineWeights::kTerms,
             "--refine-weights wants nine weights of 0 or more, dmi,contact,penetration,ee,pose,spine,size,smooth,feet "
             "(the feet weight is new: add ,",
             RefineWeights{}.feet, " to an older list of eight), not '", text, "'");
    const auto slots = w.values();
    for (int k = 0; k < RefineWeights::kTerms; ++k) *slots[size_t(k)] = read[size_t(k)];
  }
  return o;
}

std::string frame_rate(int64_t frames, double seconds) {
  if (seconds < 0.01) return "in under 0.01 s";
  const double rate = double(frames) / seconds;
  std::ostringstream s;
  s << std::fixed << std::setprecision(rate < 100 ? 1 : 0) << rate << " frames/s";
  return s.str();
}

}  // namespace meshret::cli
