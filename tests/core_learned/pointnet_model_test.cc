#include "core/learned/pointnet_model.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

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

class PointNetModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // training steps with one torch thread (LearnedEvaluator sets 2 for inference; with 2,
    // torch's OpenMP workers spin against OpenBLAS's threads: evaluator_training.h)
    torch::set_num_threads(1);
    torch::manual_seed(11);
    dir_ = fs::temp_directory_path() / ("vfas_pointnet_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = synthetic::TinyConfig();
    // a batch of box crops (some short of points, one empty) with the gripper cloud
    std::mt19937_64 rng(2);
    crops_.Resize(9, 128);
    std::fill(crops_.points_grasp.begin(), crops_.points_grasp.end(), 0.0f);
    for (int c = 0; c < crops_.num_crops; ++c) {
      const GraspSample s = synthetic::BoxSample(0, &rng, c == 8 ? 0 : 40 + 11 * c);
      std::copy(s.points_grasp.begin(), s.points_grasp.end(), crops_.mutable_crop(c).begin());
      crops_.num_points[c] = static_cast<int>(s.points_grasp.size() / 3);
      crops_.num_closing_points[c] = s.num_closing_points;
    }
    crops_.gripper_points_grasp = PandaGripperSurfacePoints(config_.gripper_points);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A network whose BatchNorm statistics are not the initial ones (a few training passes).
  PointNetEvaluatorNet TrainedALittle() {
    PointNetEvaluatorNet net(config_);
    GroupedBatch batch;
    Group(&batch);
    torch::optim::Adam opt(net->parameters(), 1e-2);
    for (int i = 0; i < 3; ++i) {
      const torch::Tensor loss = net->forward(batch).pow(2).mean();
      opt.zero_grad();
      loss.backward();
      opt.step();
    }
    net->eval();
    return net;
  }
  void Group(GroupedBatch* batch) const {
    batch->Group(config_, crops_.points_grasp, crops_.points_per_crop,
                 std::span<const int>(crops_.num_points.data(), crops_.num_crops), crops_.gripper_points_grasp);
  }
  std::vector<float> ModuleQualities(PointNetEvaluatorNet& net) const {
    GroupedBatch batch;
    Group(&batch);
    torch::NoGradGuard no_grad;
    const torch::Tensor q = torch::sigmoid(net->forward(batch));
    return std::vector<float>(q.data_ptr<float>(), q.data_ptr<float>() + q.numel());
  }

  fs::path dir_;
  PointNetEvaluatorConfig config_;
  CropBatch crops_;
};

TEST_F(PointNetModelTest, FoldedInferenceMatchesTheModuleInEvalMode) {
  PointNetEvaluatorNet net = TrainedALittle();
  const std::vector<float> expected = ModuleQualities(net);
  PointNetGraspEvaluator evaluator(*net);
  std::vector<float> q(crops_.num_crops);
  for (int round = 0; round < 2; ++round) {  // the second call reuses the buffers
    evaluator.Evaluate(crops_, q);
    for (int c = 0; c < crops_.num_crops; ++c) {
      EXPECT_NEAR(q[c], expected[c], 1e-5) << "crop " << c;
      EXPECT_GE(q[c], 0.0f);
      EXPECT_LE(q[c], 1.0f);
    }
  }
  // a smaller batch after a larger one: the same qualities for the crops it holds
  CropBatch few = crops_;
  few.Resize(3, crops_.points_per_crop);
  std::vector<float> q3(3);
  evaluator.Evaluate(few, q3);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(q3[c], expected[c], 1e-5);
  std::vector<float> none;
  CropBatch empty = crops_;
  empty.Resize(0, crops_.points_per_crop);
  evaluator.Evaluate(empty, none);
}

TEST_F(PointNetModelTest, SaveThenLoadGivesIdenticalOutputs) {
  PointNetEvaluatorNet net = TrainedALittle();
  EvaluatorModelInfo info;
  info.config = config_;
  info.held_out_objects = {"mug", "can"};
  info.training_json = R"({"command":"test"})";
  const fs::path path = dir_ / "model.pt";
  SaveEvaluatorModel(path, *net, info);
  PointNetGraspEvaluator before(*net);
  std::vector<float> q_before(crops_.num_crops), q_after(crops_.num_crops);
  before.Evaluate(crops_, q_before);

  LearnedEvaluator loaded(path);
  loaded.Evaluate(crops_, q_after);
  EXPECT_EQ(q_before, q_after);  // bit for bit
  EXPECT_EQ(loaded.info().config, config_);
  EXPECT_EQ(loaded.info().held_out_objects, info.held_out_objects);
  EXPECT_EQ(loaded.info().training_json, info.training_json);
}

TEST_F(PointNetModelTest, MissingCorruptOrMismatchedFilesThrowNamingTheFile) {
  const auto expect_error = [](const fs::path& path, const std::string& problem) {
    EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>(
        [&] { LearnedEvaluator evaluator(path); },
        {path.string(), problem}))
        << "for " << path;
  };
  expect_error(dir_ / "nope.pt", "no such weights file");

  const fs::path garbage = dir_ / "garbage.pt";
  std::ofstream(garbage) << "this is not a zip archive";
  expect_error(garbage, "not a readable weights archive");

  PointNetEvaluatorNet net = TrainedALittle();
  EvaluatorModelInfo info;
  info.config = config_;
  const fs::path good = dir_ / "good.pt";
  SaveEvaluatorModel(good, *net, info);
  {  // cut short
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(dir_ / "truncated.pt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  expect_error(dir_ / "truncated.pt", "not a readable weights archive");

  {  // an archive without the format tag
    torch::serialize::OutputArchive archive;
    archive.write("something", c10::IValue(std::string("else")));
    archive.save_to((dir_ / "foreign.pt").string());
  }
  expect_error(dir_ / "foreign.pt", "not a VFAS grasp-evaluator weights file");

  {  // the architecture says one thing, the tensors another
    PointNetEvaluatorConfig wider = config_;
    wider.sa1.mlp = {16, 40};
    PointNetEvaluatorNet other(wider);
    torch::serialize::OutputArchive archive;
    archive.write("vfas_format", c10::IValue(std::string(kEvaluatorModelFormat)));
    archive.write("config", c10::IValue(config_.ToJson()));
    archive.write("held_out_objects", c10::IValue(std::string("[]")));
    archive.write("training", c10::IValue(std::string("{}")));
    for (const auto& p : other->named_parameters()) archive.write("param/" + p.key(), p.value());
    for (const auto& b : other->named_buffers()) archive.write("buffer/" + b.key(), b.value(), true);
    archive.save_to((dir_ / "mismatch.pt").string());
  }
  expect_error(dir_ / "mismatch.pt", "has shape");

  {  // a bad architecture
    torch::serialize::OutputArchive archive;
    archive.write("vfas_format", c10::IValue(std::string(kEvaluatorModelFormat)));
    archive.write("config", c10::IValue(std::string(R"({"name":"x"})")));
    archive.save_to((dir_ / "badconfig.pt").string());
  }
  expect_error(dir_ / "badconfig.pt", "bad architecture");
}

TEST_F(PointNetModelTest, ABatchWithAnotherGripperCloudIsRejected) {
  PointNetEvaluatorNet net = TrainedALittle();
  PointNetGraspEvaluator evaluator(*net);
  CropBatch crops = crops_;
  crops.gripper_points_grasp = PandaGripperSurfacePoints(config_.gripper_points + 1);
  std::vector<float> q(crops.num_crops);
  EXPECT_THROW(evaluator.Evaluate(crops, q), std::invalid_argument);
  std::vector<float> short_q(2);
  EXPECT_THROW(evaluator.Evaluate(crops_, short_q), std::invalid_argument);
}

TEST(PointNetConfigTest, PresetsRoundTripThroughJsonAndCountTheirFlops) {
  for (const PointNetEvaluatorConfig& c : {PointNetEvaluatorConfig::Small(), PointNetEvaluatorConfig::Full()}) {
    EXPECT_EQ(PointNetEvaluatorConfig::FromJson(c.ToJson()), c);
    PointNetEvaluatorNet net(c);
    std::int64_t trainable = 0;
    for (const auto& p : net->parameters()) trainable += p.numel();
    EXPECT_EQ(trainable, c.NumParameters()) << c.name;
  }
  // MACHINE.md: the GraspNet layout is roughly 0.4 GFLOP per crop; ours is 10-20x lighter
  const double full = PointNetEvaluatorConfig::Full().FlopsPerCrop();
  const double small = PointNetEvaluatorConfig::Small().FlopsPerCrop();
  EXPECT_GT(full, 0.3e9);
  EXPECT_LT(full, 0.5e9);
  EXPECT_GT(full / small, 10.0);
  EXPECT_THROW(PointNetEvaluatorConfig::FromName("huge"), std::invalid_argument);
  EXPECT_THROW(PointNetEvaluatorConfig::FromJson("{"), std::invalid_argument);
  PointNetEvaluatorConfig bad;
  bad.sa2.centres = bad.sa1.centres + 1;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::core::learned
