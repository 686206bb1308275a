#pragma once

/// @file
/// A twin assembled from configuration: the world, its table and objects, and the robot.

#include <memory>
#include <vector>

#include "twin/sim_robot.h"
#include "twin/sim_world.h"
#include "twin/twin_config.h"

namespace vfas::twin {

/// Owns a SimWorld and the SimRobot in it (the robot is destroyed first).
class TwinScene final {
 public:
  /// Builds the world, adds the table and objects (MakeObjectModel), then loads the robot.
  /// Throws what those throw; messages name the object or file at fault.
  TwinScene(const PhysicsConfig& physics, const RobotConfig& robot, const TableConfig& table,
            const std::vector<ObjectConfig>& objects);

  SimWorld& world() { return *world_; }
  const SimWorld& world() const { return *world_; }
  SimRobot& robot() { return *robot_; }
  const SimRobot& robot() const { return *robot_; }

 private:
  std::unique_ptr<SimWorld> world_;
  std::unique_ptr<SimRobot> robot_;
};

}  // namespace vfas::twin
