#include "core/learned/evaluator_metrics.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace vfas::core::learned {
namespace {

void CheckSizes(std::size_t scores, std::size_t labels) {
  if (scores != labels) {
    throw std::invalid_argument("binary metrics: " + std::to_string(scores) + " scores for " +
                                std::to_string(labels) + " labels");
  }
}

}  // namespace

double CalcAuc(std::span<const float> scores, std::span<const std::uint8_t> labels) {
  CheckSizes(scores.size(), labels.size());
  const std::size_t n = scores.size();
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] < scores[b]; });
  // sum of the positives' ranks (1-based), tied scores sharing their mean rank
  double rank_sum = 0.0;
  std::size_t positives = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && scores[order[j]] == scores[order[i]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + 1 + j);
    for (std::size_t k = i; k < j; ++k) {
      if (labels[order[k]]) {
        rank_sum += mean_rank;
        ++positives;
      }
    }
    i = j;
  }
  const std::size_t negatives = n - positives;
  if (positives == 0 || negatives == 0) return std::numeric_limits<double>::quiet_NaN();
  const double p = static_cast<double>(positives);
  return (rank_sum - p * (p + 1.0) / 2.0) / (p * static_cast<double>(negatives));
}

BinaryMetrics CalcBinaryMetrics(std::span<const float> scores, std::span<const std::uint8_t> labels,
                                double threshold) {
  CheckSizes(scores.size(), labels.size());
  BinaryMetrics m;
  m.count = static_cast<int>(scores.size());
  int tp = 0, fp = 0, correct = 0;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    const bool predicted = scores[i] > threshold;
    const bool actual = labels[i] != 0;
    m.positives += actual;
    tp += predicted && actual;
    fp += predicted && !actual;
    correct += predicted == actual;
  }
  m.accuracy = m.count > 0 ? static_cast<double>(correct) / m.count : 0.0;
  m.precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0.0;
  m.recall = m.positives > 0 ? static_cast<double>(tp) / m.positives : 0.0;
  m.auc = CalcAuc(scores, labels);
  return m;
}

}  // namespace vfas::core::learned
