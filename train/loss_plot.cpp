#include "train/loss_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace meshret::train {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string field; std::getline(in, field, ',');) out.push_back(field);
  return out;
}

bool is_loss_column(const std::string& name) {
  return name != "step" && name != "disc_updated" && name != "dmi_pairs";
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

// The mean of the `width` values up to and including each one.
std::vector<double> moving_average(const std::vector<double>& v, size_t width) {
  std::vector<double> out(v.size());
  double sum = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= width) sum -= v[i - width];
    out[i] = sum / double(std::min(i + 1, width));
  }
  return out;
}

constexpr std::array<uint8_t, 3> kInk{30, 30, 30}, kGrey{150, 150, 150}, kRaw{175, 195, 235}, kMean{20, 60, 170},
    kFrame{205, 205, 205};

// One term's plot in the cell whose top-left corner is (x, y).
void draw_term(geo::Image& image, int x, int y, int w, int h, const std::string& name,
               const std::vector<double>& all_steps, const std::vector<double>& all_values) {
  std::vector<double> steps, values;  // the rows that have a value
  for (size_t i = 0; i < all_values.size(); ++i)
    if (std::isfinite(all_values[i])) steps.push_back(all_steps[i]), values.push_back(all_values[i]);
  const int text = 2, line = (geo::kGlyphHeight + 3) * text;
  const size_t width = std::max<size_t>(1, values.size() / 50);
  std::vector<double> mean = moving_average(values, width);
  geo::draw_text(image, x, y, name + "  " + (mean.empty() ? "-" : number(mean.back())), text, kInk);
  // The plotting area, with room for the scale on the left and the steps below.
  const int left = x + geo::text_width("-0.000E-00", 1) + 6, top = y + line + 4;
  const int right = x + w - 8, bottom = y + h - line;
  for (int k : {left, right}) geo::draw_line(image, k, top, k, bottom, kFrame);
  for (int k : {top, bottom}) geo::draw_line(image, left, k, right, k, kFrame);
  if (values.empty()) return;
  double lo = *std::min_element(values.begin(), values.end()), hi = *std::max_element(values.begin(), values.end());
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) lo -= 0.5, hi += 0.5;  // a constant term
  const double s0 = steps.front(), s1 = std::max(steps.back(), s0 + 1);
  auto px = [&](double s) { return left + (s - s0) / (s1 - s0) * (right - left); };
  auto py = [&](double v) { return bottom - (v - lo) / (hi - lo) * (bottom - top); };
  for (const std::vector<double>* series : {&values, &mean}) {
    const std::array<uint8_t, 3> colour = series == &values ? kRaw : kMean;
    for (size_t i = 1; i < series->size(); ++i)
      geo::draw_line(image, px(steps[i - 1]), py((*series)[i - 1]), px(steps[i]), py((*series)[i]), colour);
    if (series->size() == 1) geo::fill_rect(image, int(px(steps[0])) - 1, int(py((*series)[0])) - 1, 3, 3, colour);
  }
  geo::draw_text(image, x, top, number(hi), 1, kGrey);
  geo::draw_text(image, x, bottom - geo::kGlyphHeight, number(lo), 1, kGrey);
  geo::draw_text(image, left, bottom + 4, "STEP " + number(steps.front()), 1, kGrey);
  const std::string last = number(steps.back());
  geo::draw_text(image, right - geo::text_width(last, 1), bottom + 4, last, 1, kGrey);
}

}  // namespace

std::string read_loss_log(const std::string& csv_path, LossLog& log) {
  std::ifstream in(csv_path);
  if (!in) return csv_path + ": cannot open";
  std::string line;
  if (!std::getline(in, line)) return csv_path + ": empty (no header line)";
  const std::vector<std::string> header = split(line);
  if (header.empty() || header[0] != "step") return csv_path + ": line 1 is not a header starting with 'step'";
  log = LossLog{};
  std::vector<size_t> columns;
  for (size_t k = 1; k < header.size(); ++k)
    if (is_loss_column(header[k])) columns.push_back(k), log.terms.push_back(header[k]);
  log.values.resize(columns.size());
  const size_t discriminator = size_t(std::find(log.terms.begin(), log.terms.end(), "discriminator") - log.terms.begin());
  const size_t disc_updated = size_t(std::find(header.begin(), header.end(), "disc_updated") - header.begin());
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string> fields = split(line);
    if (fields.size() != header.size())
      return csv_path + ": line " + std::to_string(number) + " has " + std::to_string(fields.size()) +
             " fields, the header " + std::to_string(header.size());
    try {
      log.steps.push_back(std::stod(fields[0]));
      for (size_t c = 0; c < columns.size(); ++c) log.values[c].push_back(std::stod(fields[columns[c]]));
      // The discriminator's loss is only computed every few steps; the others log 0 for it.
      if (disc_updated < fields.size() && discriminator < columns.size() && log.values[discriminator].back() == 0)
        log.values[discriminator].back() = NAN;
    } catch (const std::exception&) {
      return csv_path + ": line " + std::to_string(number) + " holds a field that is not a number";
    }
  }
  return "";
}

geo::Image draw_loss_plot(const LossLog& log) {
  const int columns = 4, cell_w = 330, cell_h = 200, margin = 16;
  const int rows = std::max(1, int((log.terms.size() + columns - 1) / columns));
  geo::Image image(margin + columns * (cell_w + margin), margin + rows * (cell_h + margin), {252, 252, 252});
  for (size_t k = 0; k < log.terms.size(); ++k)
    draw_term(image, margin + int(k % columns) * (cell_w + margin), margin + int(k / columns) * (cell_h + margin),
              cell_w, cell_h, log.terms[k], log.steps, log.values[k]);
  return image;
}

std::string write_loss_plot(const std::string& csv_path, const std::string& png_path) {
  LossLog log;
  if (std::string e = read_loss_log(csv_path, log); !e.empty()) return e;
  return geo::write_png(png_path, draw_loss_plot(log));
}

}  // namespace meshret::train
