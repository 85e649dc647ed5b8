// Progress reporting and cooperative cancellation for long stages. The callback
// gets the stage name and the stage's completed fraction in [0, 1]; it returns false
// to ask the stage to stop, which then throws Cancelled at the next safe point.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace vitrify {

using ProgressCallback = std::function<bool(const std::string& stage, double fraction)>;

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled by the caller") {}
};

// Thin wrapper that tolerates an empty callback and throttles calls.
class Progress {
 public:
  explicit Progress(ProgressCallback cb = {}, std::string stage = {})
      : cb_(std::move(cb)), stage_(std::move(stage)) {}
  // Report `fraction`; throws Cancelled if the callback asks to stop.
  // `force` calls the callback even without progress: a stage that waits (for the
  // TetGen worker) must still give its caller the chance to cancel.
  void report(double fraction, bool force = false) {
    if (!cb_) return;
    if (!force && fraction < 1.0 && fraction - last_ < 0.005) return;
    last_ = fraction;
    if (!cb_(stage_, fraction)) throw Cancelled();
  }
  void set_stage(std::string stage) { stage_ = std::move(stage); last_ = -1.0; }

 private:
  ProgressCallback cb_;
  std::string stage_;
  double last_ = -1.0;
};

}  // namespace vitrify
