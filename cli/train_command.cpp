#include "cli/commands.h"

#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli/args.h"
#include "cli/character_flags.h"
#include "cli/command_common.h"
#include "train/distributed.h"
#include "train/trainer.h"

namespace meshret::cli {

namespace {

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
  --as-released 0|1       the released network where this one departs from it: its cross-attention
                          mask, dropout after the positional encoding, sensor coordinates
                          (t, cos phi, sin phi), per-part embeddings and PointNet norm
                          (default: on for paper, off for small and tiny; docs/DESIGN.md 8)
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
  --distill-teacher CKPT  make the teachers with this model followed by the refinement
                          (model+refine) instead of Copy+refine: train on a model's own
                          refined results (default: Copy+refine)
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

}  // namespace

int run_train_command(int argc, char** argv) {
  return guarded("train", [&] {
    Args args(argc, argv, 1,
              with_character_flags({"data", "preset", "steps", "batch", "lr", "seed", "out", "checkpoint-every", "split", "split-file",
                                    "weights", "warmup", "self-fraction", "head", "extra-inputs", "as-released", "disc-every",
                                    "disc-margin", "distill", "distill-teacher", "augment-bodies", "augment-spread"}),
              {"resume", "no-adversarial", "no-mirror", "shared-sample"});
    if (args.help()) return std::cout << kTrainHelp, 0;
    train::TrainOptions o;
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
    o.distill_teacher = args.get("distill-teacher");
    AG_CHECK(o.distill_teacher.empty() || o.weights.distill > 0, "--distill-teacher needs --distill W (a weight above 0)");
    AG_CHECK(o.weights.distill >= 0 && std::isfinite(o.weights.distill), "--distill wants a weight of 0 or more, not ",
             o.weights.distill);
    if (args.has("extra-inputs")) {
      const std::string v = args.get("extra-inputs");
      AG_CHECK(v == "0" || v == "1", "--extra-inputs wants 0 or 1, not '", v, "'");
      o.extra_inputs = v == "1";
    }
    if (args.has("as-released")) {
      const std::string v = args.get("as-released");
      AG_CHECK(v == "0" || v == "1", "--as-released wants 0 or 1, not '", v, "'");
      o.as_released = v == "1";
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
    std::ostream& log = train::distributed::is_root() ? std::cout : discarded;
    const data::Dataset d = data::load_dataset(
        args.required("data"), {.split_file = args.get("split-file"), .read = character_read_options(args)}, &log);
    // Rank 0 alone speaks; the others compute their shares in silence.
    o.progress = o.progress && train::distributed::is_root();
    const train::TrainResult r = train::train(d, o, log);
    log << "generator loss " << r.first_loss << " (first step) -> " << r.last_loss << " (mean of the last 10)\n";
    return r.interrupted ? 130 : 0;
  });
}

}  // namespace meshret::cli
