#include "cli/commands.h"

#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/character_flags.h"
#include "cli/command_common.h"
#include "train/distributed.h"
#include "train/evaluation.h"
#include "train/frame_picture.h"
#include "train/trainer.h"

namespace meshret::cli {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

int run_eval_command(int argc, char** argv) {
  return guarded("eval", [&] {
    Args args(argc, argv, 1,
              with_character_flags(with_refine_flags({"model", "data", "split", "split-file", "frames", "csv", "json", "csv-out", "json-out", "out",
                                                      "targets", "sources", "clips", "by"})),
              {});
    if (args.help()) return std::cout << kEvalHelp, 0;
    train::EvalOptions o;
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
    std::ostream& log = train::distributed::is_root() ? std::cout : discarded;
    const data::Dataset d = data::load_dataset(
        args.required("data"), {.split_file = args.get("split-file"), .read = character_read_options(args)}, &log);
    train::LoadedModel m;
    if (!args.has("model"))
      m = train::load_shipped_model(log);
    else if (args.get("model") != "none")
      m = train::load_model(args.get("model"));
    const std::vector<train::EvalRow> rows = train::evaluate_dataset(d, m.model.get(), o, log);
    if (!train::distributed::is_root()) return 0;
    train::print_table(rows, std::cout, o.group);
    if (args.has("csv-out")) train::write_csv(rows, args.get("csv-out"));
    if (args.has("json-out")) train::write_json(rows, args.get("json-out"));
    if (!o.out_dir.empty() && !rows.empty()) {
      const train::FramePicture picture =
          write_frame_picture((fs::path(o.out_dir) / "frame.png").string(), d, rows, m.model.get(), o);
      if (!picture.error.empty())
        std::cerr << "meshret eval: no picture: " << picture.error << "\n";
      else
        std::cout << "picture " << picture.path << ": " << picture.description << "\n";
    }
    return rows.empty() ? 1 : 0;
  });
}

}  // namespace meshret::cli
