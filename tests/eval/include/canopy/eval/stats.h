// Small statistics helpers shared by the canopy-eval scorers.
#pragma once

#include <vector>

namespace canopy::eval {

// Median (mean of the two middle values for an even count); NaN when empty.
// Takes a copy on purpose: it reorders its input.
double median(std::vector<double> values);

}  // namespace canopy::eval
