#include "core/learned/evaluator_training.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/grasp_crop.h"
#include "core/learned/learned_evaluator.h"
#include "tests/core_learned/synthetic_grasps.h"
#include "tests/support/expect_throw.h"

namespace vfas::core::learned {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using vfas::test::ThrowsWithMessage;

class EvaluatorTrainingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vfas_training_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(EvaluatorTrainingTest, SplitHoldsOutWholeObjectsReproducibly) {
  synthetic::WriteBoxDataset(dir_ / "data", 200, 5, 32, 1);
  const GraspDataset data = LoadGraspDataset(dir_ / "data");
  const ObjectSplit a = SplitByObject(data, 2, 0.2, 7);
  const ObjectSplit b = SplitByObject(data, 2, 0.2, 7);
  EXPECT_EQ(a.held_out_objects, b.held_out_objects);
  EXPECT_EQ(a.train, b.train);
  ASSERT_EQ(a.held_out_objects.size(), 2u);
  EXPECT_EQ(a.train.size() + a.val_grasps.size() + a.held_out.size(), 200u);
  EXPECT_EQ(a.held_out, SamplesOfObjects(data, a.held_out_objects));
  const std::set<std::string> held(a.held_out_objects.begin(), a.held_out_objects.end());
  for (int i : a.held_out) EXPECT_TRUE(held.count(data.object_names[data.object_index[i]]));
  for (const std::vector<int>* part : {&a.train, &a.val_grasps}) {
    for (int i : *part) EXPECT_FALSE(held.count(data.object_names[data.object_index[i]]));
  }
  EXPECT_GT(a.val_grasps.size(), 10u);
  // other seeds draw other objects at least once
  bool differs = false;
  for (std::uint64_t seed = 8; seed < 14; ++seed) differs |= SplitByObject(data, 2, 0.2, seed).held_out_objects != a.held_out_objects;
  EXPECT_TRUE(differs);
  EXPECT_THROW(SplitByObject(data, 5, 0.1, 1), std::invalid_argument);
}

/// Six epochs of the tiny network on the synthetic boxes, two objects held out, written to `out`.
EvaluatorTrainingConfig TinyTraining(const fs::path& out) {
  EvaluatorTrainingConfig config;
  config.arch = synthetic::TinyConfig();
  config.epochs = 6;
  config.batch_size = 16;
  config.learning_rate = 3e-3;
  config.final_learning_rate = 3e-4;
  config.held_out_objects = 2;
  config.val_grasp_fraction = 0.1;
  config.out_path = out;
  return config;
}

TEST_F(EvaluatorTrainingTest, TinyEndToEndLossFallsAndHeldOutAccuracyBeatsChance) {
  synthetic::WriteBoxDataset(dir_ / "data", 480, 6, 128, 3);
  const GraspDataset data = LoadGraspDataset(dir_ / "data");
  EvaluatorTrainingConfig config = TinyTraining(dir_ / "model.pt");
  config.log_every_batches = 10;
  config.command = "test";
  std::ostringstream log;
  const TrainingResult result = TrainEvaluator(data, config, &log);
  ASSERT_EQ(result.epochs.size(), 6u);
  EXPECT_LT(result.epochs.back().train_loss, 0.8 * result.epochs.front().train_loss) << log.str();
  const BinaryMetrics& held = result.epochs.back().held_out;
  const double chance = std::max(held.positives, held.count - held.positives) / static_cast<double>(held.count);
  EXPECT_GT(held.accuracy, chance + 0.05) << log.str();
  EXPECT_GT(held.auc, 0.75) << log.str();
  EXPECT_THAT(log.str(), HasSubstr("loss"));
  EXPECT_THAT(log.str(), HasSubstr("acc"));
  EXPECT_THAT(log.str(), HasSubstr("samples/s"));

  // the checkpoint scores the held-out objects as the last epoch did
  LearnedEvaluator evaluator(config.out_path);
  EXPECT_EQ(evaluator.info().held_out_objects, result.split.held_out_objects);
  const std::vector<float> gripper = PandaGripperSurfacePoints(config.arch.gripper_points);
  const std::vector<float> q = EvaluateSamples(evaluator, data, result.split.held_out, gripper, 50);
  const BinaryMetrics again = CalcBinaryMetrics(q, LabelsOf(data, result.split.held_out));
  EXPECT_DOUBLE_EQ(again.auc, held.auc);
}

TEST_F(EvaluatorTrainingTest, FineTuningStartsFromTheGivenWeights) {
  synthetic::WriteBoxDataset(dir_ / "data", 480, 6, 128, 3);
  const GraspDataset data = LoadGraspDataset(dir_ / "data");
  EvaluatorTrainingConfig config = TinyTraining(dir_ / "trained.pt");
  config.log_every_batches = 0;
  const double trained_auc = TrainEvaluator(data, config, nullptr).epochs.back().held_out.auc;
  ASSERT_GT(trained_auc, 0.75);

  // one epoch that can hardly move the weights: from the trained ones it scores as they do,
  // from a fresh initialisation it does not
  EvaluatorTrainingConfig still = config;
  still.epochs = 1;
  still.learning_rate = 1e-12;
  still.final_learning_rate = 1e-12;
  still.out_path = dir_ / "tuned.pt";
  still.init_path = dir_ / "trained.pt";
  std::ostringstream log;
  const TrainingResult tuned = TrainEvaluator(data, still, &log);
  EXPECT_NEAR(tuned.epochs.back().held_out.auc, trained_auc, 0.03);
  EXPECT_THAT(log.str(), ::testing::Not(HasSubstr("warning")));  // the same split held out the same objects
  LearnedEvaluator written(still.out_path);
  EXPECT_THAT(written.info().training_json, HasSubstr("trained.pt"));  // the start is recorded
  still.init_path.clear();
  EXPECT_LT(TrainEvaluator(data, still, nullptr).epochs.back().held_out.auc, trained_auc - 0.1);

  // the start must be of the architecture being trained
  EvaluatorTrainingConfig other = still;
  other.init_path = dir_ / "trained.pt";
  other.arch = PointNetEvaluatorConfig::Small();
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { TrainEvaluator(data, other, nullptr); },
                                                       {"trained.pt", "architecture"}));
}

TEST_F(EvaluatorTrainingTest, RejectsBadSettingsNamingTheField) {
  EvaluatorTrainingConfig config;
  config.batch_size = 1;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { config.Validate(); }, {"batch_size"}));
}

}  // namespace
}  // namespace vfas::core::learned
