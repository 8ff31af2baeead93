#pragma once
// A progress bar on stderr for long work: done/total, rate, ETA and a caller's text. On a
// terminal it redraws one line (at most 10 times a second); otherwise it prints a line every 5 %.

#include <chrono>
#include <functional>
#include <memory>
#include <string>

namespace meshret::train {

class ProgressBar {
 public:
  ProgressBar(int64_t total, std::string unit);
  void update(int64_t done, const std::string& text = "");
  void finish(const std::string& text = "");

 private:
  int64_t total_;
  std::string unit_;
  bool tty_;
  int64_t start_done_ = -1, last_bucket_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// A progress report (done, total, note) that draws a bar of `unit` on stderr, made at the first
// report and finished when done reaches total: meshret::RetargetOptions::progress takes one.
std::function<void(int64_t done, int64_t total, const std::string& note)> progress_bar_report(const std::string& unit);

}  // namespace meshret::train
