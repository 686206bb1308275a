#include "twin/twin_scene.h"

#include <stdexcept>

#include "twin/object_model.h"

namespace vfas::twin {

TwinScene::TwinScene(const PhysicsConfig& physics, const RobotConfig& robot, const TableConfig& table,
                     const std::vector<ObjectConfig>& objects)
    : world_(std::make_unique<SimWorld>(physics)) {
  world_->AddTable(table);
  for (const ObjectConfig& o : objects) {
    try {
      world_->AddObject(o.name, MakeObjectModel(o), o.T_world_object);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("object '" + o.name + "': " + e.what());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("object '" + o.name + "': " + e.what());
    }
  }
  robot_ = std::make_unique<SimRobot>(*world_, robot);
}

}  // namespace vfas::twin
