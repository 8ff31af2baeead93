#include "cli/commands.h"

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/character_flags.h"
#include "cli/command_common.h"
#include "files/extension.h"
#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "train/batch_retarget.h"
#include "train/distributed.h"
#include "train/progress.h"
#include "train/trainer.h"

namespace meshret::cli {

namespace fs = std::filesystem;

namespace {

const std::string kRetargetHelp = std::string(
    R"(usage: meshret retarget --source CHAR --target CHAR --motion IN.bvh --out OUT.bvh|OUT.glb [options]
       meshret retarget --source CHAR --target DIR|A,B,.. --motion DIR|IN.bvh --out OUTDIR [--format bvh|glb]

Retargets a whole clip of any length from the source character to the target character and
writes it with the input's frame time: a BVH on the target's skeleton, or a glTF file (.glb or
.gltf) with the target's mesh and skin playing the clip, which any glTF viewer or Blender opens.
The model runs on 30 fps windows with half-window overlap, blended (no seams). Reports frames
per second.

A library at once: when --motion is a folder (its .bvh, .fbx, .dae, .glb and .gltf files) or
--target names several characters (a folder of them, or a comma list), every clip goes onto
every character as OUTDIR/TARGET/CLIP.EXT, with a progress bar over the batch. A clip or
character that fails is reported with its reason and skipped; the rest go on, and the exit
status is 1 if any failed. Beside each output, CLIP.EXT.meshret.json records the settings and
input files that made it: a rerun skips what is up to date and redoes the rest, so an
interrupted batch resumes. OUTDIR/summary.csv and summary.json list every clip with its frames,
time, penetration % and contact error against the source (no ground truth needed). Under
mpirun (or srun) a batch's clips are shared out over the ranks, and rank 0 writes the summary.

options:
  --model CKPT            a training checkpoint (default: the shipped model,
                          models/meshret_small.ckpt, or the file MESHRET_MODEL names)
  --method model|copy     model (default) or the Copy baseline (rotations copied, root scaled
                          by the hip heights)
  --source, --target      character files (.npz, .glb/.gltf, .obj, .fbx)
  --motion IN.bvh         the source clip: a BVH, an FBX animation (with or without a skin), or
                          the animation of a skinned .glb/.gltf
  --out OUT.bvh|OUT.glb   the result, by its extension: .bvh, .glb or .gltf (written atomically);
                          for a batch, the output folder
  --format bvh|glb|gltf   a batch's output format (default bvh)
)") + kRefineHelp + "\n" + kCharacterFlagsHelp + R"(  --source-joint-map, --source-units, --source-up, --source-forward
                          the same for the source character (the map also for the motion;
                          without one, --joint-map); the others apply to the target

examples:
  meshret retarget --model runs/meshret/checkpoint.ckpt --source a.npz --target b.npz \
      --motion clap.bvh --out clap_on_b.bvh
  meshret retarget --method copy --source a.npz --target b.npz,c.fbx --motion clips/ \
      --out retargeted/ --format glb
)";

}  // namespace

// Every clip of --motion (a folder, or one file) onto every character of --target (a folder, or a
// comma list), into the folder --out (train/batch_retarget.h). Exit status 1 when a clip failed.
int run_batch_retarget(const Args& args, const PreparedCharacter& source, const geo::CharacterReadOptions& source_read,
                       const std::vector<std::string>& targets, RetargetOptions ro) {
  const std::string out = args.required("out");
  std::error_code ec;
  AG_CHECK(!fs::exists(out, ec) || fs::is_directory(out, ec), "--out ", out,
           " is a file, but a folder of clips or more than one target writes a folder: give a folder name");
  AG_CHECK(!fs::path(out).has_extension() || fs::is_directory(out, ec), "--out ", out,
           " looks like a file name, but a folder of clips or more than one target writes a folder "
           "OUT/TARGET/CLIP.EXT: give a folder name (and --format bvh|glb|gltf)");
  fs::create_directories(out);
  // Under mpirun the ranks share the clips out (train/batch_retarget.h); rank 0 speaks.
  std::ostream discarded(nullptr);
  std::ostream& log = train::distributed::is_root() ? std::cout : discarded;
  train::BatchOptions bo;
  bo.out_dir = out;
  const std::string format = args.get("format", "bvh");
  AG_CHECK(format == "bvh" || format == "glb" || format == "gltf", "--format must be bvh, glb or gltf, got '", format, "'");
  bo.extension = "." + format;
  ro.progress = nullptr;  // one bar over the batch instead
  ro.guard_log = nullptr;
  bo.retarget = ro;
  bo.settings = "meshret retarget batch 1\n" + describe_refinement(ro) + "\nmodel " + (ro.model ? "yes" : "no");
  for (const auto& [flag, value] : args.values())
    if (flag != "source" && flag != "target" && flag != "motion" && flag != "out") bo.settings += "\n--" + flag + " " + value;
  bo.inputs.push_back(source.file);
  if (ro.model) bo.inputs.push_back(args.has("model") ? args.get("model") : train::shipped_model_path());
  const std::vector<std::string> clips = train::motion_files(args.required("motion"));
  log << "retargeting " << clips.size() << " clip" << (clips.size() == 1 ? "" : "s") << " onto " << targets.size()
      << " character" << (targets.size() == 1 ? "" : "s") << " into " << out << "/TARGET/CLIP" << bo.extension;
  if (train::distributed::size() > 1) log << ", shared out over " << train::distributed::size() << " ranks";
  log << "\n";
  const train::BatchReport report =
      retarget_batch(source, source_read, clips, targets, character_read_options(args), bo, log);
  log << report.retargeted << " retargeted, " << report.up_to_date << " up to date (kept), " << report.failed
            << " failed; summary " << (fs::path(out) / "summary.csv").string() << " and summary.json\n";
  return report.failed ? 1 : 0;
}

int run_retarget_command(int argc, char** argv) {
  return guarded("retarget", [&] {
    std::set<std::string> flags = with_refine_flags({"model", "source", "target", "motion", "out", "method", "format"});
    for (const char* prefix : {"", "source-"})
      for (const std::string& f : character_flags(prefix)) flags.insert(f);
    Args args(argc, argv, 1, flags, {});
    if (args.help()) return std::cout << kRetargetHelp, 0;
    RetargetOptions ro = retarget_options(args, RefineOptions{}.iterations);
    ro.progress = train::progress_bar_report("frames");
    ro.guard_log = &std::cout;  // how often the penetration guard acted
    const std::string method = args.get("method", "model");
    AG_CHECK(method == "model" || method == "copy", "--method must be model or copy, got '", method, "'");
    const std::string motion = args.required("motion");
    const std::vector<std::string> targets = train::character_files(args.required("target"));
    std::error_code ec;
    const bool batch = fs::is_directory(motion, ec) || targets.size() > 1;
    AG_CHECK(batch || train::distributed::size() == 1,
             "one clip onto one character is not shared out over ranks: run it "
             "without mpirun (a folder of clips or several targets is)");
    const geo::CharacterReadOptions source_read = source_read_options(args);
    const PreparedCharacter a = data::load_character(args.required("source"), source_read);
    train::LoadedModel m;
    if (method == "model") {
      std::ostream discarded(nullptr);  // one line from rank 0, not one per rank
      m = args.has("model") ? train::load_model(args.get("model"))
                            : train::load_shipped_model(train::distributed::is_root() ? std::cout : discarded);
      ro.model = m.model.get();
    }
    if (batch) return run_batch_retarget(args, a, source_read, targets, ro);
    AG_CHECK(!args.has("format"), "--format is for a folder of clips or several targets; one clip's format is "
             "--out's extension");
    const PreparedCharacter b = data::load_character(targets[0], character_read_options(args));
    geo::MixamoClip input = load_clip(motion, nullptr, source_read.joint_map);
    input.skeleton = a.character.skeleton;
    const auto start = std::chrono::steady_clock::now();
    const geo::MixamoClip result = retarget_or_copy(a, b, input, ro);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string out = args.required("out");
    const bool bvh = files::lower_extension(out) == ".bvh";
    write_on_file_rig(out, b, result);
    std::cout << "wrote " << out << ": " << result.frame_count() << " frames on " << b.name << "'s "
              << (bvh ? "skeleton" : "mesh") << " (" << method
              << (ro.refine ? " + " + std::to_string(ro.refine) + " refinement steps" : std::string())
              << ", " << frame_rate(result.frame_count(), seconds) << ")\n";
    return 0;
  });
}

}  // namespace meshret::cli
