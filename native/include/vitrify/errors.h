// The error the stages share when a prescribed target cannot be met: the grain
// volume fraction in packing (section 2), the bond volume fraction in the bond
// iteration (eqs. 20-22).
#pragma once

#include <stdexcept>
#include <string>

namespace vitrify {

// The target cannot be reached; `best` is the closest value found.
struct UnreachableTarget : std::runtime_error {
  UnreachableTarget(const std::string& what, double best_value) : std::runtime_error(what), best(best_value) {}
  double best;
};

}  // namespace vitrify
