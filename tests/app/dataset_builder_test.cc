// `vfas dataset` (app/dataset_builder.h): a tiny dataset reads back through LoadGraspDataset
// with the counts its summary states, is byte-identical for the same seed on any number of
// threads, and bad arguments fail clearly (library and command line).

#include "app/dataset_builder.h"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/grasp_dataset.h"
#include "tests/app/vfas_cli.h"
#include "tests/support/expect_throw.h"

namespace vfas::app {
namespace {

namespace fs = std::filesystem;
using vfas::test::ThrowsWithMessage;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("vfas_dataset_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Two objects (a catalogue one and a procedural one), a handful of grasps each, small shards.
GraspDatasetConfig Tiny() {
  GraspDatasetConfig c;
  c.objects = DatasetObjectSet::kAll;
  c.num_objects = 9;  // the 8 catalogue objects and one procedural box ...
  c.grasps_per_object = 3;
  c.offsets_per_positive = 2;
  c.collision_negatives_per_candidate = 0.7;
  c.shard_size = 7;
  c.seed = 17;
  return c;
}

using vfas::test::CliResult;
using vfas::test::RunVfas;

TEST(DatasetBuilderTest, TinyDatasetReadsBackWithTheSummarysCounts) {
  GraspDatasetConfig config = Tiny();
  config.num_objects = 2;
  config.objects = DatasetObjectSet::kProcedural;  // proc_box_000, proc_cylinder_001
  const fs::path dir = TempDir("tiny");
  const nlohmann::json summary = BuildGraspDataset(config, dir);
  const core::GraspDataset data = core::LoadGraspDataset(dir);

  ASSERT_GT(data.size(), 0);
  EXPECT_EQ(data.size(), summary["totals"]["samples"].get<int>());
  EXPECT_EQ(data.points_per_crop, config.crop.points_per_crop);
  ASSERT_EQ(data.object_names.size(), 2u);
  EXPECT_EQ(data.object_names[0], "proc_box_000");
  EXPECT_EQ(data.object_names[1], "proc_cylinder_001");
  // shards of at most shard_size samples, listed in the summary
  int in_shards = 0;
  for (const nlohmann::json& shard : summary["shards"]) {
    EXPECT_TRUE(fs::exists(dir / shard["file"].get<std::string>()));
    EXPECT_LE(shard["samples"].get<int>(), config.shard_size);
    in_shards += shard["samples"].get<int>();
  }
  EXPECT_EQ(in_shards, data.size());
  EXPECT_GT(summary["shards"].size(), 1u);

  // per kind and per object counts match the samples
  std::array<int, core::kNumGraspSampleKinds> kind_count{}, kind_positive{};
  std::array<int, 2> object_count{}, object_positive{};
  int positives = 0;
  for (int i = 0; i < data.size(); ++i) {
    const auto k = static_cast<std::size_t>(data.kind[static_cast<std::size_t>(i)]);
    const auto o = static_cast<std::size_t>(data.object_index[static_cast<std::size_t>(i)]);
    const bool success = data.label[static_cast<std::size_t>(i)] == 1;
    ++kind_count[k];
    ++object_count[o];
    kind_positive[k] += success;
    object_positive[o] += success;
    positives += success;
    // crops: real points inside the crop box (plus the point noise), closing points among them
    const int n = data.num_points[static_cast<std::size_t>(i)];
    EXPECT_LE(n, config.crop.points_per_crop);
    EXPECT_LE(data.num_closing_points[static_cast<std::size_t>(i)], n);
    const std::span<const float> crop = data.crop(i);
    for (int p = 0; p < n; ++p) {
      EXPECT_LE(std::abs(crop[3 * p]), config.crop.box_half_x_m + 0.02);
      EXPECT_LE(std::abs(crop[3 * p + 1]), config.crop.box_half_y_m + 0.02);
      EXPECT_GE(crop[3 * p + 2], config.crop.box_z_min_m - 0.02);
      EXPECT_LE(crop[3 * p + 2], config.crop.box_z_max_m + 0.02);
    }
  }
  EXPECT_EQ(positives, summary["totals"]["positive"].get<int>());
  for (int k = 0; k < core::kNumGraspSampleKinds; ++k) {
    const nlohmann::json& s = summary["kinds"][std::string(core::to_string(static_cast<core::GraspSampleKind>(k)))];
    EXPECT_EQ(s["samples"].get<int>(), kind_count[static_cast<std::size_t>(k)]) << k;
    EXPECT_EQ(s["positive"].get<int>(), kind_positive[static_cast<std::size_t>(k)]) << k;
  }
  for (std::size_t o = 0; o < 2; ++o) {
    const nlohmann::json& s = summary["objects"][o];
    EXPECT_EQ(s["name"], data.object_names[o]);
    EXPECT_EQ(s["samples"].get<int>(), object_count[o]);
    EXPECT_EQ(s["positive"].get<int>(), object_positive[o]);
  }
  // every candidate (3 per object), the offsets of its positives and the collision negatives
  EXPECT_EQ(summary["objects"][0]["antipodal_candidates"].get<int>(), config.grasps_per_object);
  EXPECT_GT(kind_count[0], 0);
  EXPECT_GT(positives, 0);
  EXPECT_LT(positives, data.size());
  // most crops see the object
  EXPECT_GT(summary["crops"]["mean_points"].get<double>(), 100.0);
  // the summary on disk is the one returned
  std::ifstream in(dir / "summary.json");
  EXPECT_EQ(nlohmann::json::parse(in)["totals"], summary["totals"]);

  // an existing dataset is not overwritten unless asked
  EXPECT_THROW(BuildGraspDataset(config, dir), std::invalid_argument);
  fs::remove_all(dir);
}

TEST(DatasetBuilderTest, SameSeedGivesIdenticalBytesOnAnyNumberOfThreads) {
  GraspDatasetConfig config = Tiny();
  config.num_objects = 2;
  config.objects = DatasetObjectSet::kCatalogue;  // bottle, bowl
  config.grasps_per_object = 2;
  const fs::path a = TempDir("a"), b = TempDir("b");
  config.jobs = 1;
  BuildGraspDataset(config, a);
  config.jobs = 2;
  const nlohmann::json summary = BuildGraspDataset(config, b);
  ASSERT_GT(summary["shards"].size(), 0u);
  for (const nlohmann::json& shard : summary["shards"]) {
    const std::string file = shard["file"];
    const std::string bytes = ReadBytes(a / file);
    EXPECT_FALSE(bytes.empty());
    EXPECT_EQ(bytes, ReadBytes(b / file)) << file;
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(DatasetBuilderTest, BadConfigurationNamesTheField) {
  GraspDatasetConfig config = Tiny();
  config.jobs = 0;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { BuildGraspDataset(config, TempDir("bad")); }, {"jobs"}));
  config = Tiny();
  config.objects = DatasetObjectSet::kCatalogue;
  config.num_objects = 9;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  EXPECT_THROW(ParseDatasetObjectSet("everything"), std::invalid_argument);
  EXPECT_EQ(ParseDatasetObjectSet("procedural"), DatasetObjectSet::kProcedural);
  const std::vector<DatasetObject> objects = DatasetObjects(Tiny());
  ASSERT_EQ(objects.size(), 9u);
  EXPECT_EQ(objects[0].family, "catalogue");
  EXPECT_EQ(objects[8].model.name, "proc_box_000");
  EXPECT_EQ(objects[8].family, "box");
}

TEST(DatasetBuilderTest, CommandLineRejectsBadArgumentsWithExitTwo) {
  const fs::path dir = TempDir("cli");
  CliResult r = RunVfas("dataset --out " + dir.string() + " --jobs 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("jobs"), std::string::npos) << r.output;
  r = RunVfas("dataset --out " + dir.string() + " --objects everything");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("everything"), std::string::npos) << r.output;
  r = RunVfas("dataset --out " + dir.string() + " --label-max-slip 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("max_slip_m"), std::string::npos) << r.output;
  r = RunVfas("dataset --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--grasps-per-object"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}

TEST(DatasetBuilderTest, CommandLineWritesADataset) {
  const fs::path dir = TempDir("cli_run");
  const CliResult r = RunVfas("dataset --out " + dir.string() +
                              " --objects procedural --num-objects 1 --grasps-per-object 2 --seed 3 --jobs 1"
                              " --label-gravity 9.81 --label-hang 0.2 --label-max-slip 0.01");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("object 1/1 done"), std::string::npos) << r.output;
  const core::GraspDataset data = core::LoadGraspDataset(dir);
  EXPECT_GT(data.size(), 0);
  // the labeller's settings are in the summary
  std::ifstream in(dir / "summary.json");
  const nlohmann::json labeler = nlohmann::json::parse(in)["config"]["labeler"];
  EXPECT_DOUBLE_EQ(labeler["gravity_mps2"].get<double>(), 9.81);
  EXPECT_DOUBLE_EQ(labeler["hang_s"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(labeler["max_slip_m"].get<double>(), 0.01);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vfas::app
