#pragma once
// The progress of a job on standard error: a bar redrawn in place on a terminal, a line every
// 10 % otherwise (logs, Slurm output).
#include <cstdio>
#include <optional>
#include <string>

namespace demlab::client {

class ProgressBar {
  public:
    explicit ProgressBar(bool tty) : tty_(tty) {}
    void update(double frac, double strain, double eta, const std::string& stage) {
        if (tty_) {
            int width = 30, filled = static_cast<int>(frac * width + 0.5);
            // \x1b[K clears what a longer previous frame (another stage's name) left behind.
            std::fprintf(stderr, "\r[%s%s] %5.1f%%  strain %.5f  ETA %s  %s\x1b[K",
                         std::string(static_cast<std::size_t>(filled), '#').c_str(),
                         std::string(static_cast<std::size_t>(width - filled), '-').c_str(),
                         100 * frac, strain, fmt_eta(eta).c_str(), stage.c_str());
            std::fflush(stderr);
            dirty_ = true;
            last_strain_ = strain;
        } else if (frac >= next_report_ || frac >= 1.0) {
            std::fprintf(stderr, "progress %5.1f%% strain %.5f ETA %s\n", 100 * frac, strain,
                         fmt_eta(eta).c_str());
            next_report_ = frac + 0.1;
        }
    }
    /// The last frame of a run that ended well: 100 %, its final strain, no stage left over.
    void done(std::optional<double> final_strain) {
        if (!tty_) return;
        update(1.0, final_strain.value_or(last_strain_), 0, "done");
    }
    void line(const std::string& s) {
        if (dirty_) std::fprintf(stderr, "\n");
        dirty_ = false;
        std::fprintf(stderr, "%s\n", s.c_str());
    }
    ~ProgressBar() {
        if (dirty_) std::fprintf(stderr, "\n");
    }

  private:
    static std::string fmt_eta(double s) {
        if (s <= 0) return "-";
        char buf[32];
        if (s < 120) {
            std::snprintf(buf, sizeof buf, "%.0fs", s);
        } else {
            std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
        }
        return buf;
    }
    bool tty_;
    bool dirty_ = false;
    double last_strain_ = 0;
    double next_report_ = 0;
};

}  // namespace demlab::client
