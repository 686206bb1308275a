#pragma once

/// @file
/// Binary-classification metrics of a grasp evaluator's qualities against physics labels.

#include <cstdint>
#include <span>

namespace vfas::core::learned {

/// Metrics of scores against labels; a score above the threshold predicts success.
struct BinaryMetrics {
  int count = 0;
  int positives = 0;
  double accuracy = 0.0;   ///< correct / count
  double precision = 0.0;  ///< true positives / predicted positives (0 when none predicted)
  double recall = 0.0;     ///< true positives / positives (0 when none)
  /// Area under the ROC curve (ties count half); NaN when one class is missing.
  double auc = 0.0;
};

/// @pre scores.size() == labels.size() (std::invalid_argument otherwise)
BinaryMetrics CalcBinaryMetrics(std::span<const float> scores, std::span<const std::uint8_t> labels,
                                double threshold = 0.5);

/// The AUC alone (Mann–Whitney U over the ranks, ties averaged); NaN when one class is missing.
double CalcAuc(std::span<const float> scores, std::span<const std::uint8_t> labels);

}  // namespace vfas::core::learned
