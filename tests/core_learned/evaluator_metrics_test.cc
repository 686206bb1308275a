#include "core/learned/evaluator_metrics.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace vfas::core::learned {
namespace {

TEST(EvaluatorMetricsTest, PerfectAndReversedRankingsGiveAucOneAndZero) {
  const std::vector<std::uint8_t> labels = {0, 0, 1, 1};
  EXPECT_DOUBLE_EQ(CalcAuc(std::vector<float>{0.1f, 0.2f, 0.8f, 0.9f}, labels), 1.0);
  EXPECT_DOUBLE_EQ(CalcAuc(std::vector<float>{0.9f, 0.8f, 0.2f, 0.1f}, labels), 0.0);
}

TEST(EvaluatorMetricsTest, TiesCountHalf) {
  // one positive tied with one negative, the other pair ordered: (1 + 0.5) / 2 ... over 4 pairs
  const std::vector<std::uint8_t> labels = {0, 1, 0, 1};
  const std::vector<float> scores = {0.5f, 0.5f, 0.1f, 0.9f};
  // pairs (pos, neg): (0.5, 0.5) = 0.5, (0.5, 0.1) = 1, (0.9, 0.5) = 1, (0.9, 0.1) = 1
  EXPECT_DOUBLE_EQ(CalcAuc(scores, labels), 3.5 / 4.0);
}

TEST(EvaluatorMetricsTest, AccuracyPrecisionRecallAtTheThreshold) {
  const std::vector<std::uint8_t> labels = {1, 1, 1, 0, 0};
  const std::vector<float> scores = {0.9f, 0.6f, 0.4f, 0.7f, 0.1f};
  const BinaryMetrics m = CalcBinaryMetrics(scores, labels);
  EXPECT_EQ(m.count, 5);
  EXPECT_EQ(m.positives, 3);
  EXPECT_DOUBLE_EQ(m.accuracy, 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(m.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.recall, 2.0 / 3.0);
}

TEST(EvaluatorMetricsTest, OneClassGivesNanAucAndMismatchedSizesThrow) {
  EXPECT_TRUE(std::isnan(CalcAuc(std::vector<float>{0.1f, 0.2f}, std::vector<std::uint8_t>{1, 1})));
  EXPECT_THROW(CalcBinaryMetrics(std::vector<float>{0.1f}, std::vector<std::uint8_t>{1, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::core::learned
