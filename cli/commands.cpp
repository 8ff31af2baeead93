#include "cli/commands.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/character_flags.h"
#include "geometry/bvh_file.h"
#include "geometry/mixamo_reduction.h"
#include "meshret/retarget.h"
#include "synth/dataset.h"
#include "train/batch_retarget.h"
#include "train/distributed.h"
#include "train/evaluation.h"
#include "train/frame_picture.h"
#include "train/progress.h"
#include "train/trainer.h"

namespace meshret::cli {

namespace fs = std::filesystem;

namespace {

// "N frames/s", or how short the time was when it is too short to give a rate (plain Copy).
std::string frame_rate(int frames, double seconds) {
  if (seconds < 0.01) return "in under 0.01 s";
  std::ostringstream s;
  s << std::setprecision(3) << frames / seconds << " frames/s";
  return s.str();
}

// Runs a command body, turning errors into a message and exit code 1.
template <typename F>
int guarded(const char* command, F body) {
  try {
    return body();
  } catch (const std::exception& e) {
    if (distributed::size() > 1) {
      // One rank's failure (bad input, a non-finite loss) must stop the others, which would
      // otherwise wait for it in the next sum forever.
      std::cerr << "meshret " << command << " (rank " << distributed::rank() << " of " << distributed::size()
                << "): " << e.what() << "\n" << std::flush;
      distributed::abort_all(1);
    }
    std::cerr << "meshret " << command << ": " << e.what() << "\n";
    return 1;
  }
}

const char* kTrainHelp = R"(usage: meshret train --data DIR [options]

Trains MeshRet on a dataset folder: characters (R2ET .npz, glTF .glb/.gltf, FBX, or OBJ with a
NAME.weights file beside it) under DIR/characters/, BVH or FBX clips under DIR/motions/CHARACTER/, and
an optional DIR/manifest.json whose "split" names the training characters and clips (without
one, everything trains). The recipe of the authors' released code: each step a batch of
independent samples (a random 30-frame window of a random clip at 30 fps and a target character,
the source itself half of the time), the released losses and weights, Adam, a per-frame
discriminator trained every 4th step while it does not yet win. Shows a progress bar; writes
RUNDIR/log.csv (every loss of every step) and RUNDIR/checkpoint.ckpt (atomically, every
--checkpoint-every steps, at the end and on Ctrl-C).

options:
  --data DIR              the dataset folder (required)
  --preset NAME           tiny, small (default) or paper
  --steps N               total steps (default 2000); with --resume, the total to reach;
                          0 writes the initial weights only
  --batch B               samples (windows) per step (default 16)
  --shared-sample         one clip and one target for all of a step's windows (the first recipe)
  --head KIND             residual (default: Copy plus a small correction, so an untrained
                          model is Copy) or absolute (the released code's; needs far more steps)
  --extra-inputs 0|1      the released code's extra encoder inputs, MLPs of the source's
                          end-effector sensor velocities and root rotation added to each frame's
                          DMI token (default: on for paper, off for small and tiny)
  --lr X                  Adam learning rate (default 1e-4)
  --seed S                seed of initialisation, sampling and dropout (default 1)
  --out RUNDIR            where the checkpoint and log go (default runs/meshret)
  --checkpoint-every N    steps between checkpoints (default 250)
  --split-file FILE       a JSON file whose "split" names train_characters and train_clips
                          (default DIR/manifest.json; tools/mixamo_split.json for the real data)
  --resume                continue RUNDIR's checkpoint bit-exactly
  --no-adversarial        train without the discriminator
  --disc-every N          discriminator steps every N generator steps (default 4)
  --disc-margin P         ... only while some fake frame scores above P (default 0.3)
  --self-fraction F       share of steps whose target is the source itself (default 0.5, the paper's)
  --warmup N              raise the learning rate linearly over the first N steps (default 0)
  --weights R,D,A,V,S,G   loss weights: reconstruction, DMI, adversarial, end-effector
                          velocity, spine, global pose of the head, upper arms and shins
                          (default the released 1,5,1,1,200,5; 0 turns a term off)
  --distill W             add the distillation term, weight W (default 0: off): toward Copy+refine
                          of the same window (the refinement `meshret retarget` runs by default),
                          rotations plus every sensor's position over the arm radius; the
                          teachers are computed once, before the first step, and cached in
                          RUNDIR/distill_targets.ckpt
  --augment-bodies N      add N re-proportioned copies of every training character as targets
                          (bone lengths and girth per body region scaled within 1 +- S, girth
                          within 1 +- 2S, the mesh carried by its skin; default 0)
  --augment-spread S      their spread (default 0.15)
  --no-mirror             no left-right mirroring (by default half of the windows are mirrored:
                          Left and Right joints swapped, the motion reflected through the
                          character's left-right plane, so contacts of one hand teach the other)
  --joint-map, --units, --up, --forward
                          for every character file (and the map for the clips) of DIR, as in
                          `meshret retarget --help`

example:
  meshret synth --out data/synth && meshret train --data data/synth --preset tiny --steps 300
)";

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
                          (default 1,40,10,1,5,100,100,20,10); feet: where the source's foot
                          is planted, the target's held still and on the floor (the root may
                          then move vertically); 0 turns a term off
  --contact-gate X        in target limb diameters (default 2)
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

const std::string kInspectHelp = std::string(R"(usage: meshret inspect FILE [--json] [options]

Says what meshret makes of a character (.npz, .glb/.gltf, .obj, .fbx) or a motion (.bvh, or the
animation of an .fbx, .glb or .gltf): joints, frames and frame time, height and hip height, vertex
and triangle counts, valid sensors out of 288 and the arm radius, what was assumed about units and
axes, and every warning, so that you see at once whether a file is usable. For a BVH, FBX or glTF
file whose joints are not named as Mixamo's it prints a guessed joint map (Rigify, Unreal
mannequin, SMPL) and the joints it could not map.

  --joint-map-out FILE    write the guessed joint map to FILE (to edit, then pass as --joint-map)
)") + kCharacterFlagsHelp;

const std::string kEvalHelp = std::string(R"(usage: meshret eval --data DIR [--model CKPT|none] [options]

The evaluation table: every source/target/clip of DIR with a ground truth (DIR/ground_truth/
A__B/CLIP.bvh, or DIR/motions/B/CLIP.bvh with the same frames), Copy and the model side by side,
per split (seen/unseen target character x seen/unseen motion) and overall: MSE and root-relative
MSE (squared distances over the target's height squared), the paper's contact error (as the
authors' released evaluation computes it: forearm and hand pairs closer than a tenth of the limb
diameter in the source; "close" is how many), "contact 2R" (the project's first definition: arm
pairs within the arm's diameter), penetration % of the target and of the source clip, and the
feet: "skate", the target foot's horizontal speed in target heights per second where the source's
foot is planted (its lowest vertex within 0.02 h of the floor and slower than 0.1 h/s), and
"floor", the mean depth of the lowest foot vertex below the floor, in target heights.

Peer outputs: every DIR/peers/METHOD/SOURCE_to_TARGET_CLIP.bvh (another method's result, such as
peers/r2et/Robot_to_Mousey_Gangnam_Style.bvh) is a row of method METHOD ("r2et" -> "R2ET"),
measured against the ground truth of CLIP on TARGET over their common length at 30 fps. TARGET
may be shortened to a character's first words ("Warrok" for Warrok_W_Kurniawan). When SOURCE is
not a dataset character that performed CLIP, the ground truth on the target stands in for the
source clip in the contact error and "source %" (marked * in the table). When the methods cover
different (target, clip) pairs, a second table compares them on the pairs they all have. Peers
without a target character or a ground truth are skipped, and the log says why.

options:
  --model CKPT|none       a training checkpoint (default: the shipped model,
                          models/meshret_small.ckpt); none: Copy only
  --split test|train|all  which triples (default test: unseen character or motion)
  --split-file FILE       the split (default DIR/manifest.json)
  --targets A,B,...       instead of --split: every clip onto each of these characters, with or
                          without a ground truth (the MSE columns only where there is one); for
                          characters no Mixamo clip exists for, such as ../shared/data/mixamo's
                          Castle_Guard, Man and Mutant
  --sources A,B,...       only the clips these characters perform
  --clips C,D,...         only these clips
  --by split|target       the means per split (default) or per target character
  --frames N              evaluate the first N frames of each clip (default: all)
  --csv-out FILE          also write every row as CSV
  --json-out FILE         also write every row and the means per split and method as JSON
  --out DIR               also write the retargeted BVH files (Copy and the model) and
                          DIR/frame.png: the triple where Copy penetrates the most, at its
                          worst frame, by every method, arm vertices inside the torso in red

  --joint-map, --units, --up, --forward
                          for every character file (and the map for the clips) of DIR, as in
                          `meshret retarget --help`

With --refine N, every triple also gets the rows Copy+refine (and MeshRet+refine with a model).
"shift" is the root-relative MSE against Copy's result (0 for Copy): how far a method moves the
joints from Copy, which stands in for the MSE where there is no ground truth. Below the means, a
second table gives every method's means over Copy's on the same triples.
)") + kRefineHelp;

const char* kDemoHelp = R"(usage: meshret demo [--out DIR] [--steps N] [--seed S]

The main job on the embedded default: generates a small synthetic dataset (6 characters from
thin to obese, 25 contact-rich clips, their contact-preserving ground truth), trains the tiny
preset on its training characters and clips, and retargets the held-out clips and characters
(the first 3 s of each) three ways: Copy, the trained model (MeshRet) and Copy+refine (Copy
followed by the retarget-time refinement, as `meshret retarget` runs it by default). Among the
held-out triples, a thin performer's hands on its belly go onto an obese character (Copy sinks
them into the belly) and an obese performer's onto a thin one (Copy leaves them floating).
The refinement takes seconds per triple, about three quarters of the demo's time; the model's
output is not refined as well (no MeshRet+refine rows), which would double that.

Writes under DIR: data/ (the dataset, with pictures/), run/ (checkpoint and log.csv),
retargeted/METHOD/ (the BVH files), eval.csv and eval.json (every row), and frame.png: the
held-out triple where Copy penetrates the most, at its worst frame (where nothing penetrates,
the one where Copy loses the most contact), as source | Copy | MeshRet | Copy+refine, each
labelled with its character and the share of arm vertices inside the torso, those in red.

options:
  --out DIR     where everything goes (default runs/demo)
  --steps N     training steps (default 1000)
  --seed S      seed of the dataset and the training (default 1)
)";

}  // namespace

int run_train_command(int argc, char** argv) {
  return guarded("train", [&] {
    Args args(argc, argv, 1,
              with_character_flags({"data", "preset", "steps", "batch", "lr", "seed", "out", "checkpoint-every", "split", "split-file",
                                    "weights", "warmup", "self-fraction", "head", "extra-inputs", "disc-every",
                                    "disc-margin", "distill", "augment-bodies", "augment-spread"}),
              {"resume", "no-adversarial", "no-mirror", "shared-sample"});
    if (args.help()) return std::cout << kTrainHelp, 0;
    TrainOptions o;
    o.preset = args.get("preset", o.preset);
    o.steps = args.integer("steps", o.steps);
    o.batch = int(args.integer("batch", o.batch));
    o.lr = args.number("lr", o.lr);
    o.warmup = args.integer("warmup", o.warmup);
    o.self_fraction = args.number("self-fraction", o.self_fraction);
    o.seed = uint64_t(args.integer("seed", int64_t(o.seed)));
    o.out = args.get("out", o.out);
    o.checkpoint_every = args.integer("checkpoint-every", o.checkpoint_every);
    o.resume = args.has("resume");
    o.adversarial = !args.has("no-adversarial");
    o.mirror = !args.has("no-mirror");
    o.shared_sample = args.has("shared-sample");
    o.head = args.get("head", o.head);
    o.augment_bodies = int(args.integer("augment-bodies", 0));
    o.augment_spread = args.number("augment-spread", o.augment_spread);
    o.weights.distill = args.number("distill", 0);
    AG_CHECK(o.weights.distill >= 0 && std::isfinite(o.weights.distill), "--distill wants a weight of 0 or more, not ",
             o.weights.distill);
    if (args.has("extra-inputs")) {
      const std::string v = args.get("extra-inputs");
      AG_CHECK(v == "0" || v == "1", "--extra-inputs wants 0 or 1, not '", v, "'");
      o.extra_inputs = v == "1";
    }
    o.disc_every = int(args.integer("disc-every", o.disc_every));
    o.disc_margin = args.number("disc-margin", o.disc_margin);
    if (args.has("weights")) {
      std::array<double*, LossWeights::kTerms> w = o.weights.values();
      char end = 0;
      const int read = std::sscanf(args.get("weights").c_str(), "%lf,%lf,%lf,%lf,%lf,%lf%c", w[0], w[1], w[2], w[3],
                                   w[4], w[5], &end);
      bool ok = read == LossWeights::kTerms;
      for (const double* v : w) ok = ok && *v >= 0 && std::isfinite(*v);
      AG_CHECK(ok, "--weights wants six finite non-negative numbers REC,DMI,ADV,VEL,SPINE,POSE (the released: 1,5,1,1,200,5), "
               "not '", args.get("weights"), "'");
    }
    AG_CHECK(o.head.empty() || o.head == "absolute" || o.head == "residual", "--head wants absolute or residual, not '",
             o.head, "'");
    AG_CHECK(o.disc_every > 0 && o.disc_margin > 0 && o.disc_margin < 1,
             "--disc-every must be positive and --disc-margin in (0, 1)");
    AG_CHECK(o.steps >= 0 && o.batch > 0 && o.lr > 0 && o.warmup >= 0,
             "--batch and --lr must be positive, --steps and --warmup not negative");
    AG_CHECK(o.self_fraction >= 0 && o.self_fraction <= 1, "--self-fraction must be in [0, 1], got ", o.self_fraction);
    // One flag, one meaning: --split picks eval's triples; a split file is --split-file everywhere.
    AG_CHECK(!args.has("split"), "the split file is given with --split-file FILE (--split now only picks "
             "eval's triples: test, train or all)");
    std::ostream discarded(nullptr);  // no buffer: what is written to it goes nowhere
    std::ostream& log = distributed::is_root() ? std::cout : discarded;
    const data::Dataset d = data::load_dataset(
        args.required("data"), {.split_file = args.get("split-file"), .read = character_read_options(args)}, &log);
    // Rank 0 alone speaks; the others compute their shares in silence.
    o.progress = o.progress && distributed::is_root();
    const TrainResult r = train(d, o, log);
    log << "generator loss " << r.first_loss << " (first step) -> " << r.last_loss << " (mean of the last 10)\n";
    return r.interrupted ? 130 : 0;
  });
}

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
  std::ostream& log = distributed::is_root() ? std::cout : discarded;
  BatchOptions bo;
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
  if (ro.model) bo.inputs.push_back(args.has("model") ? args.get("model") : shipped_model_path());
  const std::vector<std::string> clips = motion_files(args.required("motion"));
  log << "retargeting " << clips.size() << " clip" << (clips.size() == 1 ? "" : "s") << " onto " << targets.size()
      << " character" << (targets.size() == 1 ? "" : "s") << " into " << out << "/TARGET/CLIP" << bo.extension;
  if (distributed::size() > 1) log << ", shared out over " << distributed::size() << " ranks";
  log << "\n";
  const BatchReport report = retarget_batch(source, source_read, clips, targets, character_read_options(args), bo, log);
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
    ro.progress = progress_bar_report("frames");
    ro.guard_log = &std::cout;  // how often the penetration guard acted
    const std::string method = args.get("method", "model");
    AG_CHECK(method == "model" || method == "copy", "--method must be model or copy, got '", method, "'");
    const std::string motion = args.required("motion");
    const std::vector<std::string> targets = character_files(args.required("target"));
    std::error_code ec;
    const bool batch = fs::is_directory(motion, ec) || targets.size() > 1;
    AG_CHECK(batch || distributed::size() == 1, "one clip onto one character is not shared out over ranks: run it "
             "without mpirun (a folder of clips or several targets is)");
    const geo::CharacterReadOptions source_read = source_read_options(args);
    const PreparedCharacter a = data::load_character(args.required("source"), source_read);
    LoadedModel m;
    if (method == "model") {
      std::ostream discarded(nullptr);  // one line from rank 0, not one per rank
      m = args.has("model") ? load_model(args.get("model"))
                            : load_shipped_model(distributed::is_root() ? std::cout : discarded);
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
    const bool bvh = fs::path(out).extension() == ".bvh";
    write_on_file_rig(out, b, result);
    std::cout << "wrote " << out << ": " << result.frame_count() << " frames on " << b.name << "'s "
              << (bvh ? "skeleton" : "mesh") << " (" << method
              << (ro.refine ? " + " + std::to_string(ro.refine) + " refinement steps" : std::string())
              << ", " << frame_rate(result.frame_count(), seconds) << ")\n";
    return 0;
  });
}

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
    if (fs::path(path).extension() == ".bvh") {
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

int run_eval_command(int argc, char** argv) {
  return guarded("eval", [&] {
    Args args(argc, argv, 1,
              with_character_flags(with_refine_flags({"model", "data", "split", "split-file", "frames", "csv", "json", "csv-out", "json-out", "out",
                                                      "targets", "sources", "clips", "by"})),
              {});
    if (args.help()) return std::cout << kEvalHelp, 0;
    EvalOptions o;
    o.refine = retarget_options(args, 0);
    AG_CHECK(!args.has("csv") && !args.has("json"), "the tables are written with --csv-out FILE and "
             "--json-out FILE (--json alone is inspect's switch)");
    o.split = args.get("split", "test");
    AG_CHECK(o.split == "test" || o.split == "train" || o.split == "all", "--split must be test, train or all");
    o.max_frames = int(args.integer("frames", 0));
    o.out_dir = args.get("out");
    o.targets = args.list("targets");
    o.sources = args.list("sources");
    o.clips = args.list("clips");
    o.group = args.get("by", "split");
    AG_CHECK(o.group == "split" || o.group == "target", "--by must be split or target, got '", o.group, "'");
    AG_CHECK(!(args.has("targets") && args.has("split")), "--targets and --split choose the triples in two ways: give one");
    // Under mpirun the triples are shared out over the ranks (train/evaluation.h); rank 0 prints.
    std::ostream discarded(nullptr);
    std::ostream& log = distributed::is_root() ? std::cout : discarded;
    const data::Dataset d = data::load_dataset(
        args.required("data"), {.split_file = args.get("split-file"), .read = character_read_options(args)}, &log);
    LoadedModel m;
    if (!args.has("model"))
      m = load_shipped_model(log);
    else if (args.get("model") != "none")
      m = load_model(args.get("model"));
    const std::vector<EvalRow> rows = evaluate_dataset(d, m.model.get(), o, log);
    if (!distributed::is_root()) return 0;
    print_table(rows, std::cout, o.group);
    if (args.has("csv-out")) write_csv(rows, args.get("csv-out"));
    if (args.has("json-out")) write_json(rows, args.get("json-out"));
    if (!o.out_dir.empty() && !rows.empty()) {
      const FramePicture picture =
          write_frame_picture((fs::path(o.out_dir) / "frame.png").string(), d, rows, m.model.get(), o);
      if (!picture.error.empty())
        std::cerr << "meshret eval: no picture: " << picture.error << "\n";
      else
        std::cout << "picture " << picture.path << ": " << picture.description << "\n";
    }
    return rows.empty() ? 1 : 0;
  });
}

int run_demo_command(int argc, char** argv) {
  return guarded("demo", [&] {
    Args args(argc, argv, 1, {"out", "steps", "seed"}, {});
    if (args.help()) return std::cout << kDemoHelp, 0;
    const std::string out = args.get("out", "runs/demo");
    const uint64_t seed = uint64_t(args.integer("seed", 1));
    const auto start = std::chrono::steady_clock::now();
    synth::DatasetOptions so;
    so.out = (fs::path(out) / "data").string();
    so.characters = 6;
    // 25 clips, not 24, so that the held-out triples show Copy failing both ways. Clip i is
    // performed by character i % 6 (thin, obese, average, heavy, random, thin; the sixth is held
    // out), has kind i % 11 and is held out when i % 5 == 4: the 25th, hands_on_belly_025, is by
    // the thin Synth01 and held out, so it goes onto the obese Synth02 (Copy sinks the hands
    // into the belly, 9 % of the arm vertices over its first 3 s), while hands_on_belly_014 of
    // the obese Synth02 goes onto the held-out thin Synth06 (the hands float off its belly).
    // With 24 clips Copy penetrated 0.02 % on the held-out triples, nothing to show or to fix.
    so.clips = 25;
    so.seed = seed;
    std::cout << "1/3 writing a synthetic dataset to " << so.out << "\n";
    const synth::DatasetReport report = synth::write_dataset(so);
    AG_CHECK(report.ok(), report.error);
    const data::Dataset d = data::load_dataset(so.out, {}, &std::cout);
    std::cout << "2/3 training the tiny preset\n";
    TrainOptions o;
    o.out = (fs::path(out) / "run").string();
    o.preset = "tiny";
    o.steps = args.integer("steps", 1000);
    o.batch = 4;
    o.lr = 1e-3;
    o.seed = seed;
    const TrainResult r = train(d, o, std::cout);
    std::cout << "3/3 retargeting the held-out clips onto the held-out characters: Copy, the model, Copy+refine\n";
    LoadedModel m = load_model(r.checkpoint);
    EvalOptions eo;
    eo.out_dir = (fs::path(out) / "retargeted").string();
    eo.max_frames = 90;  // the first 3 s of each held-out clip keep the demo short
    // Copy+refine too, but not MeshRet+refine: it would double the refinement's time, which is
    // most of the demo's.
    eo.refine.refine = RefineOptions{}.iterations;
    eo.refine_model = false;
    const std::vector<EvalRow> rows = evaluate_dataset(d, m.model.get(), eo, std::cout);
    print_table(rows, std::cout);
    write_csv(rows, (fs::path(out) / "eval.csv").string());
    write_json(rows, (fs::path(out) / "eval.json").string());

    // A picture of the held-out triple where Copy penetrates the most (train/frame_picture.h).
    const FramePicture picture = write_frame_picture((fs::path(out) / "frame.png").string(), d, rows, m.model.get(), eo);
    if (!picture.error.empty())
      std::cerr << "meshret demo: no picture: " << picture.error << "\n";
    else
      std::cout << "picture " << picture.path << ": " << picture.description << "\n";
    const double minutes = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 60;
    std::cout << "demo finished in " << minutes << " min: dataset " << so.out << ", checkpoint " << r.checkpoint
              << ", retargeted BVH files " << eo.out_dir << ", table " << (fs::path(out) / "eval.csv").string() << "\n";
    return 0;
  });
}

}  // namespace meshret::cli
