#include "train/progress.h"

#include <unistd.h>

#include <cstdio>

namespace meshret::train {

ProgressBar::ProgressBar(int64_t total, std::string unit)
    : total_(total), unit_(std::move(unit)), tty_(isatty(fileno(stderr))), start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(int64_t done, const std::string& text) {
  const auto now = std::chrono::steady_clock::now();
  if (start_done_ < 0) start_done_ = done, start_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? double(done - start_done_) / elapsed : 0;
  // Before any progress since the first update there is no rate to tell, rather than a rate of 0.
  char speed[96] = "rate --  ETA --";
  if (rate > 0) {
    const int eta = int(double(total_ - done) / rate);
    std::snprintf(speed, sizeof speed, "%.2f %s/s  ETA %dm%02ds", rate, unit_.c_str(), eta / 60, eta % 60);
  }
  const int64_t bucket = total_ > 0 ? done * 20 / total_ : 0;
  if (tty_) {
    if (done < total_ && std::chrono::duration<double>(now - last_draw_).count() < 0.1) return;
    last_draw_ = now;
    const int width = 24, filled = total_ > 0 ? int(width * done / total_) : 0;
    std::fprintf(stderr, "\r[%.*s%*s] %lld/%lld %s  %s  %s\033[K", filled, "########################", width - filled, "",
                 (long long)done, (long long)total_, unit_.c_str(), speed, text.c_str());
  } else if (bucket != last_bucket_ || done == total_) {
    last_bucket_ = bucket;
    std::fprintf(stderr, "%lld/%lld %s  %s  %s\n", (long long)done, (long long)total_, unit_.c_str(), speed,
                 text.c_str());
  }
  std::fflush(stderr);
}

void ProgressBar::finish(const std::string& text) {
  update(total_, text);
  if (tty_) std::fprintf(stderr, "\n");
}

std::function<void(int64_t, int64_t, const std::string&)> progress_bar_report(const std::string& unit) {
  auto bar = std::make_shared<std::unique_ptr<ProgressBar>>();
  return [bar, unit](int64_t done, int64_t total, const std::string& note) {
    if (!*bar) *bar = std::make_unique<ProgressBar>(total, unit);
    if (done < total) {
      (*bar)->update(done, note);
    } else {
      (*bar)->finish(note);
      bar->reset();  // a next clip starts a new bar
    }
  };
}

}  // namespace meshret::train
