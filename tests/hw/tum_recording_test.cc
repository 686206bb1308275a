#include "hw/tum_recording.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/hw/recording_test_util.h"

namespace vfas::hw {
namespace {

namespace fs = std::filesystem;
using test::RandomFrame;
using test::SameImage;
using test::ScratchDir;
using test::WriteText;

core::CameraIntrinsics SmallCamera() { return core::CameraIntrinsics{64, 48, 50.5, 51.25, 31.75, 23.5}; }

// The message of the RecordingError `f` throws, or "" when it throws none.
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "";
}

core::JointState State(double t_s, double q0) {
  core::JointState s;
  s.timestamp_s = t_s;
  s.q = Eigen::VectorXd::LinSpaced(7, q0, q0 + 0.6);
  s.qd = Eigen::VectorXd::Constant(7, 0.1 * q0);
  s.tau = Eigen::VectorXd::Constant(7, -2.0 * q0);
  return s;
}

TEST(TumRecordingTest, WriterThenReaderRoundTripsToTheQuantisedFrame) {
  const ScratchDir dir("roundtrip");
  const fs::path rec = dir.path() / "rec";
  std::vector<core::RgbdFrame> written;
  {
    RecordingWriter writer(rec, SmallCamera(), {});
    for (int i = 0; i < 4; ++i) {
      written.push_back(RandomFrame(SmallCamera(), 0.1 + i / 30.0, 10 + i));
      writer.WriteFrame(written.back());
      writer.WriteJointState(State(0.1 + i / 30.0, 0.01 * i), 0.04 + 0.001 * i);
    }
    EXPECT_EQ(writer.frames_written(), 4);
    EXPECT_EQ(writer.joint_states_written(), 4);
    EXPECT_EQ(writer.depth_out_of_range(), 0);
  }
  for (const char* file : {"camera.yaml", "rgb.txt", "depth.txt", "camera_poses.txt", "joint_states.csv"}) {
    EXPECT_TRUE(fs::is_regular_file(rec / file)) << file;
  }
  const RecordingReader reader(rec);
  ASSERT_EQ(reader.num_frames(), 4);
  EXPECT_TRUE(reader.stats().has_poses);
  EXPECT_EQ(reader.camera().depth_scale, 10000.0);
  for (int i = 0; i < 4; ++i) {
    const core::RgbdFrame read = reader.ReadFrame(i);
    const core::RgbdFrame expected = QuantizeFrame(written[static_cast<std::size_t>(i)], 10000.0);
    EXPECT_TRUE(SameImage(read.color, expected.color)) << i;
    EXPECT_TRUE(SameImage(read.depth, expected.depth)) << i;
    EXPECT_EQ(read.timestamp_s, expected.timestamp_s);
    EXPECT_TRUE(read.T_base_camera.matrix() == expected.T_base_camera.matrix()) << i;  // bit for bit
    EXPECT_EQ(read.intrinsics.fx, SmallCamera().fx);
    EXPECT_EQ(read.intrinsics.cy, SmallCamera().cy);
    // and the quantisation is small: 0.05 mm, 1 µs, 1e-15 in the pose
    const cv::Mat& d = written[static_cast<std::size_t>(i)].depth;
    EXPECT_LE(cv::norm(read.depth, d, cv::NORM_INF), 0.5 / 10000.0 + 1e-7);
    EXPECT_NEAR(read.timestamp_s, written[static_cast<std::size_t>(i)].timestamp_s, 5e-7);
    EXPECT_TRUE(read.T_base_camera.isApprox(written[static_cast<std::size_t>(i)].T_base_camera, 1e-12));
  }
  ASSERT_EQ(reader.num_joints(), 7);
  ASSERT_EQ(reader.joint_states().size(), 4u);
  const RecordedJointState& s2 = reader.joint_states()[2];
  EXPECT_TRUE(s2.state.q == State(0.0, 0.02).q);
  EXPECT_TRUE(s2.state.qd == State(0.0, 0.02).qd);
  EXPECT_TRUE(s2.state.tau == State(0.0, 0.02).tau);
  EXPECT_DOUBLE_EQ(*s2.gripper_width_m, 0.042);
  // interpolated halfway between rows 1 and 2
  const auto mid = reader.JointStateAt(0.5 * (reader.joint_states()[1].state.timestamp_s +
                                              reader.joint_states()[2].state.timestamp_s));
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->state.q[0], 0.015, 1e-12);
  EXPECT_NEAR(*mid->gripper_width_m, 0.0415, 1e-12);
  // outside the rows: the first and last
  EXPECT_EQ(reader.JointStateAt(-5.0)->state.q[0], 0.0);
  EXPECT_DOUBLE_EQ(reader.JointStateAt(99.0)->state.q[0], 0.03);
}

TEST(TumRecordingTest, WriterKeepsTumsLayout) {
  const ScratchDir dir("layout");
  {
    RecordingWriterConfig config;
    config.source = "scenarios/default.yaml";
    RecordingWriter writer(dir.path(), SmallCamera(), config);
    writer.WriteFrame(RandomFrame(SmallCamera(), 1305031102.175304, 1));
  }
  std::ifstream in(dir.path() / "rgb.txt");
  std::string l1, l2, l3, l4;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::getline(in, l4);
  EXPECT_EQ(l1, "# color images");
  EXPECT_EQ(l2, "# file: 'scenarios/default.yaml'");
  EXPECT_EQ(l3, "# timestamp filename");
  EXPECT_EQ(l4, "1305031102.175304 rgb/1305031102.175304.png");
  const cv::Mat depth = cv::imread((dir.path() / "depth/1305031102.175304.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth.type(), CV_16UC1);
  const cv::Mat rgb = cv::imread((dir.path() / "rgb/1305031102.175304.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(rgb.type(), CV_8UC3);
  std::ifstream joints(dir.path() / "camera_poses.txt");
  std::getline(joints, l1);
  std::getline(joints, l2);
  std::getline(joints, l3);
  EXPECT_EQ(l3, "# timestamp tx ty tz qx qy qz qw");
}

TEST(TumRecordingTest, FixedCameraAndNoExtrinsics) {
  const ScratchDir dir("fixed");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.3, -0.2, 1.1);
  T.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  {
    RecordingWriterConfig config;
    config.fixed_T_base_camera = T;
    RecordingWriter writer(dir.path() / "fixed", SmallCamera(), config);
    for (int i = 0; i < 2; ++i) {
      core::RgbdFrame frame = RandomFrame(SmallCamera(), 0.5 * i, 1 + i);
      EXPECT_THROW(writer.WriteFrame(frame), std::invalid_argument) << "a pose other than the fixed one";
      frame.T_base_camera = T;
      writer.WriteFrame(frame);
    }
  }
  EXPECT_FALSE(fs::exists(dir.path() / "fixed" / "camera_poses.txt"));
  const RecordingReader fixed(dir.path() / "fixed");
  EXPECT_FALSE(fixed.stats().has_poses);
  ASSERT_TRUE(fixed.camera().T_base_camera);
  EXPECT_TRUE(fixed.ReadFrame(1).T_base_camera.isApprox(T, 1e-12));

  // the same recording without camera.yaml's pose: a static camera at the origin
  fs::copy(dir.path() / "fixed", dir.path() / "origin", fs::copy_options::recursive);
  WriteText(dir.path() / "origin" / "camera.yaml",
            "width: 64\nheight: 48\nfx: 50.5\nfy: 51.25\ncx: 31.75\ncy: 23.5\ndepth_scale: 10000\n");
  const RecordingReader origin(dir.path() / "origin");
  EXPECT_TRUE(origin.ReadFrame(0).T_base_camera.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(origin.joint_states().empty());
  EXPECT_FALSE(origin.JointStateAt(0.0));
}

TEST(TumRecordingTest, PairsImagesLikeAssociatePy) {
  // colour at 30 Hz, depth 7 ms later and one depth image missing, one extra colour image
  const ScratchDir dir("assoc");
  const core::CameraIntrinsics k = SmallCamera();
  WriteText(dir.path() / "camera.yaml", "width: 64\nheight: 48\nfx: 50\nfy: 50\ncx: 32\ncy: 24\ndepth_scale: 5000\n");
  std::string rgb = "# color images\n", depth = "# depth maps\n";
  fs::create_directories(dir.path() / "rgb");
  fs::create_directories(dir.path() / "depth");
  const core::RgbdFrame f = RandomFrame(k, 0.0, 3);
  for (int i = 0; i < 6; ++i) {
    const std::string t = FormatTimestamp(100.0 + i / 30.0);
    const std::string td = FormatTimestamp(100.007 + i / 30.0);
    cv::imwrite((dir.path() / "rgb" / (t + ".png")).string(), f.color);
    rgb += t + " rgb/" + t + ".png\n";
    if (i == 2) continue;
    cv::imwrite((dir.path() / "depth" / (td + ".png")).string(), DepthToUnits(f.depth, 5000.0));
    depth += td + " depth/" + td + ".png\n";
  }
  WriteText(dir.path() / "rgb.txt", rgb);
  WriteText(dir.path() / "depth.txt", depth);
  const RecordingReader reader(dir.path());
  // frame 2's colour lies 26 ms from the nearest depth: beyond 20 ms, unpaired
  ASSERT_EQ(reader.num_frames(), 5);
  EXPECT_EQ(reader.stats().unpaired_rgb, 1);
  EXPECT_EQ(reader.stats().unpaired_depth, 0);
  for (const RecordedFrame& frame : reader.frames()) {
    EXPECT_NEAR(frame.depth_timestamp_s - frame.timestamp_s, 0.007, 1e-6);
  }
  EXPECT_NEAR(reader.frames()[2].timestamp_s, 100.0 + 3 / 30.0, 1e-6);

  RecordingReaderConfig strict;
  strict.max_association_difference_s = 0.005;
  EXPECT_NE(ErrorOf([&] { RecordingReader r(dir.path(), strict); }).find("no usable frame"), std::string::npos);
}

TEST(TumRecordingTest, InterpolatesPosesAndDropsFramesWithoutOne) {
  const ScratchDir dir("poses");
  {
    RecordingWriter writer(dir.path(), SmallCamera(), {});
    for (int i = 0; i < 5; ++i) writer.WriteFrame(RandomFrame(SmallCamera(), 1.0 + 0.1 * i, 1));
  }
  // replace the poses: a trajectory at 20 Hz from 1.05 s to 1.35 s, moving along x at 1 m/s
  std::string poses = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  for (int j = 0; j <= 6; ++j) {
    const double t = 1.05 + 0.05 * j;
    poses += FormatTimestamp(t) + " " + std::to_string(t - 1.0) + " 0 0.5 0 0 0.3826834323650898 0.9238795325112867\n";
  }
  WriteText(dir.path() / "groundtruth.txt", poses);
  fs::remove(dir.path() / "camera_poses.txt");
  std::ifstream in(dir.path() / "camera.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WriteText(dir.path() / "camera.yaml", yaml + "poses: groundtruth.txt\n");
  const RecordingReader reader(dir.path());
  // frames at 1.0 (45 ms before the first pose) and 1.4 (beyond the last by 50 ms) are dropped
  ASSERT_EQ(reader.num_frames(), 3);
  EXPECT_EQ(reader.stats().frames_without_pose, 2);
  for (int i = 0; i < 3; ++i) {
    const RecordedFrame& f = reader.frames()[static_cast<std::size_t>(i)];
    EXPECT_NEAR(f.T_base_camera.translation().x(), f.timestamp_s - 1.0, 1e-9);
    EXPECT_NEAR(Eigen::AngleAxisd(f.T_base_camera.linear()).angle(), M_PI / 4, 1e-9);
  }
}

TEST(TumRecordingTest, MissingAndBadFilesNameTheFileAndLine) {
  const ScratchDir dir("errors");
  const fs::path rec = dir.path() / "rec";
  {
    RecordingWriter writer(rec, SmallCamera(), {});
    writer.WriteFrame(RandomFrame(SmallCamera(), 0.0, 1));
    writer.WriteFrame(RandomFrame(SmallCamera(), 0.1, 2));
    writer.WriteJointState(State(0.0, 0.0));
  }
  EXPECT_NE(ErrorOf([&] { RecordingReader r(dir.path() / "nowhere"); }).find("nowhere: no such recording folder"),
            std::string::npos);

  auto with = [&](const std::string& tag, const std::string& file, const std::string& text) {
    const fs::path copy = dir.path() / tag;
    fs::copy(rec, copy, fs::copy_options::recursive);
    if (text.empty()) {
      fs::remove(copy / file);
    } else {
      WriteText(copy / file, text);
    }
    return copy;
  };
  const fs::path no_camera = with("no_camera", "camera.yaml", "");
  EXPECT_EQ(ErrorOf([&] { RecordingReader r(no_camera); }), (no_camera / "camera.yaml").string() + ": no such file");

  const fs::path no_rgb = with("no_rgb", "rgb.txt", "");
  EXPECT_NE(ErrorOf([&] { RecordingReader r(no_rgb); }).find((no_rgb / "rgb.txt").string() + ": cannot open"),
            std::string::npos);

  const fs::path bad_line = with("bad_line", "depth.txt", "# depth maps\n0.000000 depth/0.000000.png\nabc\n");
  EXPECT_EQ(ErrorOf([&] { RecordingReader r(bad_line); }),
            (bad_line / "depth.txt").string() + ":3: expected 'timestamp filename', got 'abc'");

  const fs::path missing_image = with("missing_image", "rgb.txt", "0.000000 rgb/0.000000.png\n0.100000 rgb/gone.png\n");
  EXPECT_NE(ErrorOf([&] { RecordingReader r(missing_image); }).find((missing_image / "rgb.txt").string() + ":2: image"),
            std::string::npos);

  const fs::path backwards = with("backwards", "rgb.txt", "0.100000 rgb/0.100000.png\n0.000000 rgb/0.000000.png\n");
  EXPECT_EQ(ErrorOf([&] { RecordingReader r(backwards); }),
            (backwards / "rgb.txt").string() + ":2: timestamp 0.000000 does not increase over the previous line's");

  const fs::path bad_pose = with("bad_pose", "camera_poses.txt", "# poses\n0.0 1 2 3 0 0 0\n");
  EXPECT_NE(ErrorOf([&] { RecordingReader r(bad_pose); }).find((bad_pose / "camera_poses.txt").string() + ":2: expected"),
            std::string::npos);

  const fs::path bad_joints = with("bad_joints", "joint_states.csv", "timestamp_s,q1_rad,q2_rad\n0.0,1,2\n0.1,1\n");
  EXPECT_EQ(ErrorOf([&] { RecordingReader r(bad_joints); }),
            (bad_joints / "joint_states.csv").string() + ":3: expected 3 fields like the header, got 2");
  const fs::path bad_column = with("bad_column", "joint_states.csv", "timestamp_s,q1_rad,speed\n");
  EXPECT_NE(ErrorOf([&] { RecordingReader r(bad_column); }).find(":1: unknown column 'speed'"), std::string::npos);

  // camera.yaml is read strictly, errors at line and column
  const fs::path bad_yaml = with("bad_yaml", "camera.yaml", "width: 64\nheight: 48\nfx: 50\nfy: 50\ncx: 32\ncy: 24\n"
                                                            "depth_scale: 1000\nfocal: 3\n");
  EXPECT_EQ(ErrorOf([&] { RecordingReader r(bad_yaml); }),
            (bad_yaml / "camera.yaml").string() +
                ":8:1: focal: unknown key (allowed: width, height, fx, fy, cx, cy, depth_scale, distortion, "
                "T_base_camera, poses)");
  const fs::path no_scale = with("no_scale", "camera.yaml", "width: 64\nheight: 48\nfx: 50\nfy: 50\ncx: 32\ncy: 24\n");
  EXPECT_NE(ErrorOf([&] { RecordingReader r(no_scale); }).find("missing key 'depth_scale'"), std::string::npos);
  const fs::path quoted = with("quoted", "camera.yaml", "width: 64\nheight: 48\nfx: '50'\nfy: 50\ncx: 32\ncy: 24\n"
                                                        "depth_scale: 1000\n");
  EXPECT_EQ(ErrorOf([&] { RecordingReader r(quoted); }), (quoted / "camera.yaml").string() + ":3:5: fx: expected a number");

  // an image of the wrong size names the image
  const fs::path wrong_size = with("wrong_size", "camera.yaml", "width: 32\nheight: 48\nfx: 50\nfy: 50\ncx: 16\ncy: 24\n"
                                                                "depth_scale: 10000\n");
  const RecordingReader reader(wrong_size);
  EXPECT_NE(ErrorOf([&] { reader.ReadFrame(0); }).find("rgb/0.000000.png: image is 64 x 48"), std::string::npos);
}

TEST(TumRecordingTest, WriterRefusesMisuse) {
  const ScratchDir dir("misuse");
  RecordingWriter writer(dir.path() / "rec", SmallCamera(), {});
  EXPECT_NE(ErrorOf([&] { RecordingWriter again(dir.path() / "rec", SmallCamera(), {}); }).find("already holds"),
            std::string::npos);
  writer.WriteFrame(RandomFrame(SmallCamera(), 1.0, 1));
  EXPECT_THROW(writer.WriteFrame(RandomFrame(SmallCamera(), 1.0000001, 2)), std::invalid_argument);  // same µs
  core::CameraIntrinsics other = SmallCamera();
  other.fx = 60.0;
  EXPECT_THROW(writer.WriteFrame(RandomFrame(other, 2.0, 3)), std::invalid_argument);
  writer.WriteJointState(State(1.0, 0.1));
  EXPECT_THROW(writer.WriteJointState(State(0.9, 0.1)), std::invalid_argument);
  core::JointState fewer = State(2.0, 0.1);
  fewer.q.conservativeResize(6);
  EXPECT_THROW(writer.WriteJointState(fewer), std::invalid_argument);
  RecordingWriterConfig bad;
  bad.depth_scale = 0.0;
  EXPECT_THROW(RecordingWriter(dir.path() / "bad", SmallCamera(), bad), std::invalid_argument);
}

TEST(TumRecordingTest, TrackerSeedsRoundTripToTheQuantisedPose) {
  const ScratchDir dir("seeds");
  const fs::path rec = dir.path() / "rec";
  std::vector<Eigen::Isometry3d> seeds;
  {
    RecordingWriter writer(rec, SmallCamera(), {});
    for (int i = 0; i < 3; ++i) {
      const double t = 0.1 + i / 30.0;
      writer.WriteFrame(RandomFrame(SmallCamera(), t, 20 + i));
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(0.3 + 0.1 * i, Eigen::Vector3d(1.0, 2.0, -0.5).normalized()).toRotationMatrix();
      T.translation() = Eigen::Vector3d(0.5 + 0.01 * i, -0.02, 0.3);
      writer.WriteTrackerSeed(t, T);
      seeds.push_back(T);
    }
    // misuse: time going back, a sheared pose, NaN
    EXPECT_THROW(writer.WriteTrackerSeed(0.1, seeds[0]), std::invalid_argument);
    Eigen::Isometry3d sheared = seeds[0];
    sheared.linear()(0, 1) += 0.1;
    EXPECT_THROW(writer.WriteTrackerSeed(1.0, sheared), std::invalid_argument);
    Eigen::Isometry3d nan = seeds[0];
    nan.translation().x() = std::nan("");
    EXPECT_THROW(writer.WriteTrackerSeed(1.0, nan), std::invalid_argument);
  }
  const RecordingReader reader(rec);
  ASSERT_TRUE(reader.has_tracker_seeds());
  for (int i = 0; i < reader.num_frames(); ++i) {
    const std::optional<Eigen::Isometry3d> seed = reader.TrackerSeedAt(reader.frames()[i].timestamp_s);
    ASSERT_TRUE(seed.has_value()) << i;
    EXPECT_TRUE(seed->matrix() == QuantizePose(seeds[i]).matrix()) << i;  // bit for bit
    EXPECT_LT((seed->matrix() - seeds[i].matrix()).cwiseAbs().maxCoeff(), 1e-15) << i;
  }
  EXPECT_FALSE(reader.TrackerSeedAt(0.5).has_value());
  // a malformed line names the file and the line
  WriteText(rec / "tracker_seeds.txt", "0.1 1 2 3\n");
  EXPECT_NE(ErrorOf([&] { RecordingReader bad(rec); }).find("tracker_seeds.txt:1:"), std::string::npos);
}

TEST(TumRecordingTest, DepthBeyondSixteenBitsIsNoDataAndCounted) {
  cv::Mat depth(2, 2, CV_32FC1);
  depth.at<float>(0, 0) = 0.25f;
  depth.at<float>(0, 1) = 7.0f;  // beyond 65535 / 10000 m
  depth.at<float>(1, 0) = std::nanf("");
  depth.at<float>(1, 1) = -1.0f;
  std::int64_t lost = 0;
  const cv::Mat units = DepthToUnits(depth, 10000.0, &lost);
  EXPECT_EQ(units.at<std::uint16_t>(0, 0), 2500);
  EXPECT_EQ(units.at<std::uint16_t>(0, 1), 0);
  EXPECT_EQ(units.at<std::uint16_t>(1, 0), 0);
  EXPECT_EQ(units.at<std::uint16_t>(1, 1), 0);
  EXPECT_EQ(lost, 1);
  const cv::Mat back = DepthFromUnits(units, 10000.0);
  EXPECT_FLOAT_EQ(back.at<float>(0, 0), 0.25f);
  EXPECT_EQ(back.at<float>(0, 1), 0.f);
}

TEST(TumRecordingTest, UndistortsWhenTheCameraHasDistortion) {
  const ScratchDir dir("distortion");
  const core::CameraIntrinsics k = SmallCamera();
  {
    RecordingWriterConfig config;
    config.distortion = {0.0, 0.0, 0.0, 0.0, 0.0};
    RecordingWriter writer(dir.path() / "zero", k, config);
    writer.WriteFrame(RandomFrame(k, 0.0, 5));
    config.distortion = {-0.2, 0.05, 0.0, 0.0, 0.0};
    RecordingWriter barrel(dir.path() / "barrel", k, config);
    barrel.WriteFrame(RandomFrame(k, 0.0, 5));
  }
  const RecordingReader zero(dir.path() / "zero");
  EXPECT_EQ(zero.camera().distortion.size(), 5u);
  EXPECT_TRUE(SameImage(zero.ReadFrame(0).depth, QuantizeFrame(RandomFrame(k, 0.0, 5), 10000.0).depth));
  const RecordingReader barrel(dir.path() / "barrel");
  const core::RgbdFrame undistorted = barrel.ReadFrame(0);
  EXPECT_EQ(undistorted.depth.size(), cv::Size(k.width, k.height));
  // the centre stays, the periphery moves
  const core::RgbdFrame raw = zero.ReadFrame(0);
  EXPECT_EQ(undistorted.depth.at<float>(24, 32), raw.depth.at<float>(24, 32));
  EXPECT_GT(cv::norm(undistorted.depth, raw.depth, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace vfas::hw
