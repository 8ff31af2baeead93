#include "cli/character_flags.h"

#include "files/atomic_file.h"

#include <fstream>
#include <ostream>
#include <sstream>

#include "autograd/check.h"
#include "files/extension.h"
#include "formats/file_formats.h"
#include "formats/mixamo_reduction.h"
#include "formats/motion_fbx.h"
#include "formats/motion_gltf.h"
#include "meshret/evaluate.h"

namespace meshret::cli {

const char* kCharacterFlagsHelp = R"(your own character or motion (FBX, glTF, BVH whose joints are not named as Mixamo's, A-pose,
metres, another facing):
  --joint-map FILE        '<your joint> <Mixamo joint>' per line (`meshret inspect FILE` prints a
                          guess to start from); without one, Mixamo names, then the Rigify,
                          Unreal mannequin and SMPL conventions are tried
  --units U               cm, m, mm, in, ft or cm per unit (default: the file's UnitScaleFactor
                          for FBX, else metres when the mesh is under 10 units tall)
  --up AXIS, --forward AXIS
                          the character's up and facing axes in the file (+X, -X, +Y, -Y, +Z,
                          -Z; default: the file's axes for FBX, then Hips->Head and the arms)
)";

std::set<std::string> character_flags(const std::string& prefix) {
  return {prefix + "joint-map", prefix + "units", prefix + "up", prefix + "forward"};
}

std::set<std::string> with_character_flags(std::set<std::string> flags) {
  for (const std::string& f : character_flags()) flags.insert(f);
  return flags;
}

geo::CharacterReadOptions character_read_options(const Args& args, const std::string& prefix) {
  geo::CharacterReadOptions o;
  if (args.has(prefix + "joint-map")) {
    const std::string e = geo::read_joint_name_map(args.get(prefix + "joint-map"), o.joint_map);
    AG_CHECK(e.empty(), "--", prefix, "joint-map: ", e);
  }
  if (args.has(prefix + "units")) {
    AG_CHECK(geo::parse_units(args.get(prefix + "units"), o.convention.unit_scale), "--", prefix,
             "units wants cm, m, mm, dm, in, ft or a positive number of cm per unit, not '", args.get(prefix + "units"), "'");
  }
  for (const char* axis : {"up", "forward"}) {
    const std::string flag = prefix + axis;
    if (!args.has(flag)) continue;
    Eigen::Vector3d v;
    AG_CHECK(geo::parse_axis(args.get(flag), v), "--", flag, " wants one of +X, -X, +Y, -Y, +Z, -Z, not '",
             args.get(flag), "'");
    (std::string(axis) == "up" ? o.convention.up : o.convention.forward) = args.get(flag);
  }
  return o;
}

geo::CharacterReadOptions source_read_options(const Args& args) {
  geo::CharacterReadOptions o = character_read_options(args, "source-");
  if (o.joint_map.empty()) o.joint_map = character_read_options(args).joint_map;
  return o;
}

void print_joint_map_guess(const std::string& file, const std::string& out, std::ostream& os) {
  std::vector<std::string> names;
  if (!geo::file_joint_names(file, names).empty()) return;  // no skeleton to guess from
  const geo::JointMapGuess g = geo::guess_joint_map(names);
  if (g.convention == "mixamo" && g.missing.empty() && out.empty()) return;
  const std::string text = geo::format_joint_map(g, file);
  if (!out.empty()) {
    const std::string error = files::write_file_atomically(out, text);
    AG_CHECK(error.empty(), "cannot write the joint map: ", error);
    os << "  joint map (" << (g.convention.empty() ? "no known convention" : g.convention + " names") << ") written to "
       << out << "\n";
  } else {
    os << "  joint map guessed from the names (" << (g.convention.empty() ? "no known convention" : g.convention)
       << "); save it with --joint-map-out FILE, edit, pass with --joint-map FILE:\n";
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) os << "    " << line << "\n";
  }
  if (!g.missing.empty()) {
    os << "  joints not found (" << g.missing.size() << " of 22):";
    for (const std::string& m : g.missing) os << " " << m;
    os << "\n";
  }
}

namespace {

// Why `file` gives no motion: it has none (its reader's error contains `none_marker`), or the one
// it has is not usable. False, for print_file_animation to return.
bool print_no_animation(const std::string& file, const std::string& error, const char* none_marker, std::ostream& os) {
  if (error.find(none_marker) != std::string::npos)
    os << file << ": no animation in it\n";
  else
    os << file << ": no usable animation (" << error << ")\n";
  return false;
}

}  // namespace

bool print_file_animation(const std::string& file, const geo::JointNameMap& joint_map, std::ostream& os) {
  const std::string ext = files::lower_extension(file);
  if (ext == ".glb" || ext == ".gltf") {
    geo::GltfMotionOptions o;
    o.joint_map = joint_map;
    const geo::GltfMotionResult r = geo::load_motion_gltf(file, o);
    if (!r.ok()) return print_no_animation(file, r.error, "has 0 animation(s)", os);
    os << file << ": motion, " << r.clip.frame_count() << " frames at " << r.clip.frame_time << " s ("
       << 1 / r.clip.frame_time << " fps) on the 22 joints\n";
    for (const std::string& w : r.warnings) os << "  warning: " << w << "\n";
    return true;
  }
  if (ext != ".fbx" && ext != ".dae") return false;
  geo::FbxMotionOptions o;
  o.joint_map = joint_map;
  const geo::BvhReadResult r = geo::read_fbx_motion(file, o);
  if (!r.ok()) return print_no_animation(file, r.error, ": no animation", os);
  geo::MixamoReductionOptions ro;
  ro.name_map = joint_map;
  const geo::MixamoReductionResult reduced = geo::reduce_to_mixamo(r.bvh, file, ro);
  os << file << ": motion, " << r.bvh.joint_count() << " joints, " << r.bvh.frame_count() << " frames at "
     << r.bvh.frame_time << " s (" << 1 / r.bvh.frame_time << " fps)\n"
     << "  22-joint Mixamo reduction: " << (reduced.ok() ? "ok" : reduced.error) << "\n";
  for (const std::string& w : r.warnings) os << "  " << (w.find(": assumed") != std::string::npos ? "" : "warning: ") << w << "\n";
  for (const std::string& w : reduced.warnings) os << "  warning: " << w << "\n";
  return reduced.ok();
}

}  // namespace meshret::cli
