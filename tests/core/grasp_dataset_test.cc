#include "core/grasp_dataset.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vfas::core {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class GraspDatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vfas_dataset_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static GraspSample MakeSample(int object, bool success, int num_points, std::mt19937* rng) {
    std::uniform_real_distribution<float> u(-0.1f, 0.1f);
    GraspSample s;
    s.object_index = object;
    s.success = success;
    s.kind = success ? GraspSampleKind::kAntipodal : GraspSampleKind::kOffsetLateral;
    s.T_object_grasp = Eigen::Translation3d(0.01, -0.02, 0.03) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
    for (int i = 0; i < 3 * num_points; ++i) s.points_grasp.push_back(u(*rng));
    s.num_closing_points = num_points / 2;
    return s;
  }

  fs::path dir_;
};

TEST_F(GraspDatasetTest, RoundTripsSamplesAcrossShardsWithinTheQuantum) {
  std::mt19937 rng(7);
  std::vector<GraspSample> written;
  {
    GraspShardWriter a(dir_ / "shard_0000.vgd", 16, {"mug", "can"});
    GraspShardWriter b(dir_ / "shard_0001.vgd", 16, {"can", "box"});
    for (int i = 0; i < 5; ++i) {
      written.push_back(MakeSample(i % 2, i % 3 == 0, 3 + i, &rng));
      a.Add(written.back());
    }
    written.push_back(MakeSample(1, true, 16, &rng));  // "box" in shard b
    b.Add(written.back());
    a.Close();
    b.Close();
    EXPECT_EQ(a.num_samples(), 5);
  }
  const GraspDataset d = LoadGraspDataset(dir_);
  ASSERT_EQ(d.size(), 6);
  EXPECT_EQ(d.points_per_crop, 16);
  EXPECT_EQ(d.object_names, (std::vector<std::string>{"mug", "can", "box"}));
  const std::vector<int> expected_object = {0, 1, 0, 1, 0, 2};
  for (int i = 0; i < d.size(); ++i) {
    const GraspSample& s = written[i];
    EXPECT_EQ(d.object_index[i], expected_object[i]);
    EXPECT_EQ(d.label[i], s.success ? 1 : 0);
    EXPECT_EQ(d.kind[i], s.kind);
    EXPECT_EQ(d.num_points[i], static_cast<int>(s.points_grasp.size() / 3));
    EXPECT_EQ(d.num_closing_points[i], s.num_closing_points);
    const auto crop = d.crop(i);
    for (std::size_t k = 0; k < crop.size(); ++k) {
      const float expected = k < s.points_grasp.size() ? s.points_grasp[k] : 0.0f;  // zero padding
      EXPECT_NEAR(crop[k], expected, 0.5 * kGraspDatasetPointScaleM + 1e-7);
    }
    EXPECT_NEAR(d.pose_object_grasp[7 * i + 0], 0.01, 1e-7);
    EXPECT_NEAR(d.pose_object_grasp[7 * i + 4], std::sin(0.15), 1e-6);  // qy
  }
  const std::vector<int> pick = {5, 0};
  const GraspDataset sub = d.Subset(pick);
  ASSERT_EQ(sub.size(), 2);
  EXPECT_EQ(sub.object_index[0], 2);
  EXPECT_EQ(sub.crop(0)[0], d.crop(5)[0]);
}

TEST_F(GraspDatasetTest, RejectsBadSamplesNamingTheField) {
  GraspShardWriter w(dir_ / "shard_0000.vgd", 4, {"mug"});
  std::mt19937 rng(1);
  GraspSample s = MakeSample(1, true, 2, &rng);
  EXPECT_THAT([&] { w.Add(s); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("object_index 1")));
  s = MakeSample(0, true, 5, &rng);
  EXPECT_THAT([&] { w.Add(s); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("exceed points_per_crop")));
  s = MakeSample(0, true, 2, &rng);
  s.points_grasp[1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT([&] { w.Add(s); }, ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("not finite")));
  EXPECT_THROW(GraspShardWriter(dir_ / "x.vgd", 4, {"a", "a"}), std::invalid_argument);
  EXPECT_THROW(GraspShardWriter(dir_ / "x.vgd", 0, {"a"}), std::invalid_argument);
}

TEST_F(GraspDatasetTest, CorruptTruncatedOrMissingShardsGiveErrorsNamingTheFile) {
  const fs::path path = dir_ / "shard_0000.vgd";
  {
    GraspShardWriter w(path, 8, {"mug"});
    std::mt19937 rng(3);
    for (int i = 0; i < 4; ++i) w.Add(MakeSample(0, true, 8, &rng));
  }
  const auto size = fs::file_size(path);
  {  // flip one byte in the middle
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    f.put('\x5a');
  }
  EXPECT_THAT([&] { LoadGraspDataset(dir_); },
              ::testing::ThrowsMessage<std::runtime_error>(AllOf(HasSubstr("shard_0000.vgd"), HasSubstr("checksum"))));
  fs::resize_file(path, size / 3);
  EXPECT_THROW(LoadGraspDataset(dir_), std::runtime_error);
  std::ofstream(path, std::ios::trunc) << "not a shard at all, really";
  EXPECT_THAT([&] { LoadGraspDataset(dir_); }, ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("bad magic")));
  fs::remove(path);
  EXPECT_THAT([&] { LoadGraspDataset(dir_); }, ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("no shard")));
  EXPECT_THAT([&] { LoadGraspDataset(dir_ / "nope"); }, ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("no such dataset")));
}

}  // namespace
}  // namespace vfas::core
