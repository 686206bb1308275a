#include "hw/live_backend.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace vfas::hw {
namespace {

// The message of the std::runtime_error `f` throws, or "" when it throws none.
template <typename F>
std::string RuntimeErrorOf(F f) {
  try {
    f();
  } catch (const std::invalid_argument&) {
    return "(invalid_argument)";
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(LiveBackendTest, SelectingLiveWithoutTheLibrariesSaysHowToEnableThem) {
  if (RealSenseBuiltIn() && FrankaBuiltIn()) GTEST_SKIP() << "both libraries are built in here";
  const std::string message = RuntimeErrorOf([] { RequireLiveBackend("realsense", "franka"); });
  ASSERT_FALSE(message.empty());
  EXPECT_NE(message.find("backend 'live' needs"), std::string::npos) << message;
  EXPECT_NE(message.find("docs/hardware.md"), std::string::npos) << message;
  EXPECT_NE(message.find("cmake -S"), std::string::npos) << message;
  if (!RealSenseBuiltIn()) {
    EXPECT_NE(message.find("librealsense2"), std::string::npos) << message;
    EXPECT_NE(message.find("github.com/IntelRealSense/librealsense"), std::string::npos) << message;
  }
  if (!FrankaBuiltIn()) {
    EXPECT_NE(message.find("libfranka"), std::string::npos) << message;
  }
}

TEST(LiveBackendTest, FactoriesOfDevicesNotBuiltInThrowTheSameMessage) {
  if (!RealSenseBuiltIn()) {
    EXPECT_EQ(RuntimeErrorOf([] { MakeRealSenseSource({}, [](double) { return Eigen::Isometry3d::Identity(); }); }),
              RealSenseMissingMessage());
  }
  if (!FrankaBuiltIn()) {
    FrankaConfig config;
    config.robot_ip = "172.16.0.2";
    EXPECT_EQ(RuntimeErrorOf([&] { MakeFrankaPorts(config); }), FrankaMissingMessage());
  }
}

TEST(LiveBackendTest, ConfigurationIsCheckedFirst) {
  EXPECT_THROW(RequireLiveBackend("kinect", "franka"), std::invalid_argument);
  EXPECT_THROW(RequireLiveBackend("realsense", "ur5"), std::invalid_argument);
  EXPECT_THROW(MakeFrankaPorts(FrankaConfig{}), std::invalid_argument);  // no robot_ip
  RealSenseConfig camera;
  camera.fps = 0;
  EXPECT_THROW(MakeRealSenseSource(camera, [](double) { return Eigen::Isometry3d::Identity(); }),
               std::invalid_argument);
  EXPECT_THROW(MakeRealSenseSource({}, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::hw
