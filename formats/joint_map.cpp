#include "formats/joint_map.h"

#include "geometry/skeleton.h"

#include <algorithm>
#include <cctype>
#include <sstream>

namespace geo {

std::string mapped_joint_name(const std::string& raw, const JointNameMap& map) {
  if (auto it = map.find(raw); it != map.end()) return it->second;
  const std::string stripped = strip_joint_prefix(raw);
  if (auto it = map.find(stripped); it != map.end()) return it->second;
  return stripped;
}

std::vector<std::string> unmapped_joints(const std::vector<std::string>& names, const JointNameMap& map) {
  std::vector<char> found(kMixamoJoints, 0);
  for (const std::string& n : names) {
    const std::string m = mapped_joint_name(n, map);
    for (int k = 0; k < kMixamoJoints; ++k) found[size_t(k)] |= m == mixamo_joint_names()[size_t(k)];
  }
  std::vector<std::string> missing;
  for (int k = 0; k < kMixamoJoints; ++k)
    if (!found[size_t(k)]) missing.push_back(mixamo_joint_names()[size_t(k)]);
  return missing;
}

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool starts_with(const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; }

// Lower case, namespace dropped, rig-specific prefixes dropped.
std::string normalise(const std::string& raw) {
  std::string s = raw;
  const size_t cut = s.find_last_of(":|");
  if (cut != std::string::npos) s = s.substr(cut + 1);
  s = lower(s);
  for (const char* p : {"def-", "org-", "m_avg_", "f_avg_"})
    if (starts_with(s, p)) return s.substr(std::string(p).size());
  return s;
}

struct Side {
  const char* joint;  // 22 name without Left/Right
  const char* rigify;
  const char* unreal;
  const char* smpl_long;
  const char* smpl_short;
};
// One row per sided joint: the name of each convention without its side marker.
const Side kSides[] = {
    {"UpLeg", "thigh", "thigh", "hip", "hip"},           {"Leg", "shin", "calf", "knee", "knee"},
    {"Foot", "foot", "foot", "ankle", "ankle"},          {"ToeBase", "toe", "ball", "foot", "foot"},
    {"Shoulder", "shoulder", "clavicle", "collar", "collar"}, {"Arm", "upper_arm", "upperarm", "shoulder", "shoulder"},
    {"ForeArm", "forearm", "lowerarm", "elbow", "elbow"}, {"Hand", "hand", "hand", "wrist", "wrist"},
};

// normalised name -> 22 name, per convention.
std::map<std::string, std::string> table(const std::string& convention, const std::vector<std::string>& names) {
  std::map<std::string, std::string> t;
  if (convention == "mixamo") {
    for (const std::string& n : mixamo_joint_names()) t[lower(n)] = n;
  } else if (convention == "rigify") {
    t = {{"spine", "Hips"}, {"spine.001", "Spine"}, {"spine.002", "Spine1"}, {"spine.003", "Spine2"},
         {"spine.004", "Neck"}, {"spine.006", "Head"}};
    // A metarig without the upper neck bone has its head at spine.005.
    if (std::none_of(names.begin(), names.end(), [](const std::string& n) { return normalise(n) == "spine.006"; }))
      t["spine.005"] = "Head";
    for (const Side& s : kSides) {
      t[std::string(s.rigify) + ".l"] = std::string("Left") + s.joint;
      t[std::string(s.rigify) + ".r"] = std::string("Right") + s.joint;
    }
  } else if (convention == "unreal") {
    t = {{"pelvis", "Hips"}, {"spine_01", "Spine"}, {"spine_02", "Spine1"}, {"neck_01", "Neck"}, {"head", "Head"}};
    // UE4 has spine_01..03, UE5's Manny spine_01..05: the highest one carries the neck and
    // clavicles, as Spine2 does; the ones between fold into it.
    int top = 3;
    for (const std::string& n : names) {
      const std::string s = normalise(n);
      if (starts_with(s, "spine_") && s.size() == 8 && std::isdigit(static_cast<unsigned char>(s[6])) &&
          std::isdigit(static_cast<unsigned char>(s[7])))
        top = std::max(top, std::stoi(s.substr(6)));
    }
    t[std::string("spine_0") + char('0' + std::min(top, 9))] = "Spine2";
    for (const Side& s : kSides) {
      t[std::string(s.unreal) + "_l"] = std::string("Left") + s.joint;
      t[std::string(s.unreal) + "_r"] = std::string("Right") + s.joint;
    }
  } else if (convention == "smpl") {
    t = {{"pelvis", "Hips"}, {"spine1", "Spine"}, {"spine2", "Spine1"}, {"spine3", "Spine2"}, {"neck", "Neck"},
         {"head", "Head"}};
    for (const Side& s : kSides) {
      t[std::string("left_") + s.smpl_long] = std::string("Left") + s.joint;
      t[std::string("right_") + s.smpl_long] = std::string("Right") + s.joint;
      t[std::string("l_") + s.smpl_short] = std::string("Left") + s.joint;
      t[std::string("r_") + s.smpl_short] = std::string("Right") + s.joint;
    }
  }
  return t;
}

}  // namespace

JointMapGuess guess_joint_map(const std::vector<std::string>& names) {
  JointMapGuess best;
  size_t best_found = 0;
  for (const char* convention : {"mixamo", "rigify", "unreal", "smpl"}) {
    const std::map<std::string, std::string> t = table(convention, names);
    JointMapGuess g;
    g.convention = convention;
    std::map<std::string, std::string> by_joint;  // 22 name -> file name
    for (const std::string& n : names) {
      auto it = t.find(normalise(n));
      if (it == t.end()) continue;
      auto& slot = by_joint[it->second];
      // Rigify keeps ORG- and DEF- copies of a bone; the DEF- one is skinned.
      if (slot.empty() || (starts_with(lower(n), "def-") && !starts_with(lower(slot), "def-"))) slot = n;
    }
    for (const auto& [joint, file] : by_joint) g.map[file] = joint;
    for (const std::string& n : mixamo_joint_names())
      if (!by_joint.count(n)) g.missing.push_back(n);
    if (by_joint.size() > best_found) {
      best_found = by_joint.size();
      best = g;
    }
  }
  if (best_found == 0) {
    best.missing.assign(mixamo_joint_names().begin(), mixamo_joint_names().end());
    best.convention.clear();
  }
  return best;
}

std::string format_joint_map(const JointMapGuess& g, const std::string& file) {
  std::ostringstream s;
  s << "# meshret joint map for " << file << ": '<joint in the file> <one of the 22 Mixamo joints>' per line\n";
  s << "# guessed: " << (g.convention.empty() ? "no known convention" : g.convention + " names") << "; edit and pass "
    << "it with --joint-map FILE\n";
  // In the order of the 22, so the file reads like the skeleton.
  for (const std::string& joint : mixamo_joint_names())
    for (const auto& [name, target] : g.map)
      if (target == joint) s << name << " " << joint << "\n";
  for (const std::string& m : g.missing) s << "# missing: " << m << " (add a line '<your joint> " << m << "')\n";
  return s.str();
}

}  // namespace geo

namespace geo {

namespace {

JointMatch match_with(const std::vector<std::string>& names, const std::vector<int>& parents, const JointNameMap& map,
                      const std::string& file) {
  JointMatch m;
  m.map_used = map;
  const auto& names22 = mixamo_joint_names();
  m.joint_of.assign(kMixamoJoints, -1);
  m.kept.assign(names.size(), -1);
  for (size_t j = 0; j < names.size(); ++j) {
    const std::string n = mapped_joint_name(names[j], map);
    for (int k = 0; k < kMixamoJoints; ++k) {
      if (n != names22[size_t(k)]) continue;
      if (m.joint_of[size_t(k)] >= 0) {
        m.error = file + ": joints '" + names[size_t(m.joint_of[size_t(k)])] + "' and '" + names[j] + "' both map to " +
                  names22[size_t(k)];
        return m;
      }
      m.joint_of[size_t(k)] = int(j);
      m.kept[j] = k;
    }
  }
  std::string missing;
  for (int k = 0; k < kMixamoJoints; ++k)
    if (m.joint_of[size_t(k)] < 0) missing += (missing.empty() ? "" : ", ") + names22[size_t(k)];
  if (!missing.empty()) {
    m.error = file + ": joint(s) of the 22-joint Mixamo skeleton not found: " + missing +
              (map.empty() ? " (names are matched after stripping a 'mixamorig:' style prefix; `meshret inspect FILE` "
                             "prints a joint map to edit and pass with --joint-map)"
                           : " (not in the joint map either; add a line '<your joint> <missing joint>' per joint)");
    return m;
  }
  for (int k = 0; k < kMixamoJoints; ++k) {
    int a = parents[size_t(m.joint_of[size_t(k)])];
    while (a >= 0 && m.kept[size_t(a)] < 0) a = parents[size_t(a)];
    const int got = a >= 0 ? m.kept[size_t(a)] : -1;
    const int want = mixamo_parents()[size_t(k)];
    if (got != want) {
      m.error = file + ": joint '" + names[size_t(m.joint_of[size_t(k)])] + "' (" + names22[size_t(k)] + ") hangs under " +
                (got >= 0 ? "'" + names22[size_t(got)] + "'" : std::string("no kept joint")) + ", expected " +
                (want >= 0 ? "'" + names22[size_t(want)] + "'" : std::string("the root"));
      return m;
    }
  }
  return m;
}

}  // namespace

JointMatch match_mixamo_joints(const std::vector<std::string>& names, const std::vector<int>& parents,
                               const JointNameMap& map, const std::string& file) {
  JointMatch m = match_with(names, parents, map, file);
  if (m.ok() || !map.empty()) return m;
  const JointMapGuess g = guess_joint_map(names);
  if (!g.complete() || g.convention == "mixamo") return m;
  JointMatch guessed = match_with(names, parents, g.map, file);
  if (!guessed.ok()) return m;
  guessed.guessed = g.convention;
  return guessed;
}

}  // namespace geo
