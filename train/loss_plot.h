#pragma once
// The training loss plot: OUT/loss.png drawn from OUT/log.csv (train/trainer.h), one small plot
// per loss term (total, rec, dmi, adv, ee_velocity, spine, global_pose, discriminator), each on
// its own vertical scale, since the terms differ by orders of magnitude. Each plot shows every
// step's value in a light colour, a moving average over about a fiftieth of the steps in a dark
// one, the scale's ends on the left, the first and last step below, and the last average in the
// title. The trainer redraws it at every checkpoint.

#include <string>
#include <vector>

#include "formats/image.h"

namespace meshret::train {

struct LossLog {
  std::vector<std::string> terms;           // the plotted columns, in the file's order
  std::vector<double> steps;                // per row
  std::vector<std::vector<double>> values;  // per term, per row; NaN where a step has no value
                                            // (the discriminator's, between its updates)
};

// Reads log.csv: a header line, then one row per step. Columns that are not losses (step,
// disc_updated, dmi_pairs) are left out. "" or an error naming the file and the line.
std::string read_loss_log(const std::string& csv_path, LossLog& log);

geo::Image draw_loss_plot(const LossLog& log);

// read_loss_log, draw_loss_plot and write_png; "" or an error.
std::string write_loss_plot(const std::string& csv_path, const std::string& png_path);

}  // namespace meshret::train
