#include "cli/commands.h"

#include <chrono>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/command_common.h"
#include "synth/dataset.h"
#include "train/evaluation.h"
#include "train/frame_picture.h"
#include "train/trainer.h"

namespace meshret::cli {

namespace fs = std::filesystem;

namespace {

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
    train::TrainOptions o;
    o.out = (fs::path(out) / "run").string();
    o.preset = "tiny";
    o.steps = args.integer("steps", 1000);
    o.batch = 4;
    o.lr = 1e-3;
    o.seed = seed;
    const train::TrainResult r = train::train(d, o, std::cout);
    std::cout << "3/3 retargeting the held-out clips onto the held-out characters: Copy, the model, Copy+refine\n";
    train::LoadedModel m = train::load_model(r.checkpoint);
    train::EvalOptions eo;
    eo.out_dir = (fs::path(out) / "retargeted").string();
    eo.max_frames = 90;  // the first 3 s of each held-out clip keep the demo short
    // Copy+refine too, but not MeshRet+refine: it would double the refinement's time, which is
    // most of the demo's.
    eo.refine.refine = RefineOptions{}.iterations;
    eo.refine_model = false;
    const std::vector<train::EvalRow> rows = train::evaluate_dataset(d, m.model.get(), eo, std::cout);
    train::print_table(rows, std::cout);
    train::write_csv(rows, (fs::path(out) / "eval.csv").string());
    train::write_json(rows, (fs::path(out) / "eval.json").string());

    // A picture of the held-out triple where Copy penetrates the most (train/frame_picture.h).
    const train::FramePicture picture =
        write_frame_picture((fs::path(out) / "frame.png").string(), d, rows, m.model.get(), eo);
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
