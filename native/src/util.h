// Small helpers the stages share (private to the core): stage timings and the
// fixed-point numbers of error messages.
#pragma once

#include <chrono>
#include <string>

namespace vitrify {

using Clock = std::chrono::steady_clock;

// Seconds elapsed since t0 (the report's per-stage timings).
double seconds_since(Clock::time_point t0);

// x with `digits` decimals ("0.400"), for messages that quote fractions.
std::string fmt(double x, int digits = 4);

}  // namespace vitrify
