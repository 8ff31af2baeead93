#include "cli/commands.h"

#include <cstring>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/character_flags.h"
#include "cli/command_common.h"
#include "files/extension.h"
#include "formats/bvh_file.h"
#include "formats/mixamo_reduction.h"
#include "meshret/sensors.h"

namespace meshret::cli {

namespace fs = std::filesystem;

namespace {

const std::string kInspectHelp = std::string(R"(usage: meshret inspect FILE [--json] [options]

Says what meshret makes of a character (.npz, .glb/.gltf, .obj, .fbx) or a motion (.bvh, or the
animation of an .fbx, .glb or .gltf): joints, frames and frame time, height and hip height, vertex
and triangle counts, valid sensors out of 288 and the arm radius, what was assumed about units and
axes, and every warning, so that you see at once whether a file is usable. For a BVH, FBX or glTF
file whose joints are not named as Mixamo's it prints a guessed joint map (Rigify, Unreal
mannequin, SMPL) and the joints it could not map.

  --joint-map-out FILE    write the guessed joint map to FILE (to edit, then pass as --joint-map)
)") + kCharacterFlagsHelp;

}  // namespace

int run_inspect_command(int argc, char** argv) {
  return guarded("inspect", [&] {
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h"))
      return std::cout << kInspectHelp, argc < 2 ? 2 : 0;
    const std::string path = argv[1];
    std::set<std::string> flags = character_flags();
    flags.insert("joint-map-out");
    const Args args(argc, argv, 2, flags, {"json"});
    const bool json = args.has("json");
    const geo::CharacterReadOptions read_options = character_read_options(args);
    if (!json) print_joint_map_guess(path, args.get("joint-map-out"), std::cout);
    if (files::lower_extension(path) == ".bvh") {
      const geo::BvhReadResult read = geo::read_bvh(path);
      AG_CHECK(read.ok(), read.error);
      const geo::MixamoReductionResult reduced = geo::reduce_to_mixamo(read.bvh, path, {read_options.joint_map});
      std::vector<std::string> warnings = read.warnings;
      warnings.insert(warnings.end(), reduced.warnings.begin(), reduced.warnings.end());
      if (json) {
        std::cout << "{\"file\": \"" << path << "\", \"kind\": \"motion\", \"joints\": " << read.bvh.joint_count()
                  << ", \"frames\": " << read.bvh.frame_count() << ", \"frame_time\": " << read.bvh.frame_time
                  << ", \"mixamo22\": " << (reduced.ok() ? "true" : "false") << ", \"warnings\": " << warnings.size()
                  << "}\n";
      } else {
        std::cout << path << ": motion, " << read.bvh.joint_count() << " joints, " << read.bvh.frame_count()
                  << " frames at " << read.bvh.frame_time << " s (" << 1 / read.bvh.frame_time << " fps)\n"
                  << "  22-joint Mixamo reduction: " << (reduced.ok() ? "ok" : reduced.error) << "\n";
        for (const std::string& w : warnings) std::cout << "  warning: " << w << "\n";
      }
      return reduced.ok() ? 0 : 1;
    }
    const bool motion = !json && print_file_animation(path, read_options.joint_map, std::cout);
    const geo::CharacterLoadResult r = geo::read_character_file(path, read_options);
    if (!r.ok() && motion) return std::cout << "  no character in it (" << r.error << ")\n", 0;
    AG_CHECK(r.ok(), r.error);
    const geo::Character& ch = r.character;
    const SensorSet sensors = derive_sensors(ch);
    std::vector<std::string> warnings = ch.warnings;
    if (ch.partial_mesh) warnings.push_back("not usable for training or evaluation: the mesh does not cover the body");
    if (sensors.arm_radius <= 0) warnings.push_back("no valid arm sensor: the contact error is undefined");
    if (json) {
      std::cout << "{\"file\": \"" << path << "\", \"kind\": \"character\", \"joints\": " << ch.skeleton.joint_count()
                << ", \"vertices\": " << ch.vertex_count() << ", \"triangles\": " << ch.face_count()
                << ", \"height\": " << ch.height << ", \"hip_height\": " << ch.hip_height
                << ", \"valid_sensors\": " << sensors.valid_count() << ", \"arm_radius\": " << sensors.arm_radius
                << ", \"usable\": " << (ch.partial_mesh || sensors.arm_radius <= 0 ? "false" : "true")
                << ", \"warnings\": [";
      for (size_t i = 0; i < warnings.size(); ++i) {
        std::string w = warnings[i];
        for (size_t k = 0; k < w.size(); ++k)
          if (w[k] == '"' || w[k] == '\\') w.insert(k++, 1, '\\');
        std::cout << (i ? ", " : "") << '"' << w << '"';
      }
      std::cout << "]}\n";
    } else {
      std::cout << path << ": character, " << ch.skeleton.joint_count() << " joints, " << ch.vertex_count()
                << " vertices, " << ch.face_count() << " triangles\n"
                << "  height " << ch.height << " cm, hip height " << ch.hip_height << " cm\n"
                << "  sensors: " << sensors.valid_count() << " of " << sensors.size() << " valid, arm radius " << sensors.arm_radius
                << " cm\n";
      if (!ch.assumed.empty()) std::cout << "  " << ch.assumed << "\n";
      for (const std::string& w : warnings) std::cout << "  warning: " << w << "\n";
    }
    return ch.partial_mesh ? 1 : 0;
  });
}

}  // namespace meshret::cli
