# planner/: kinematics (KDL from the URDF), the FCL collision world, the OMPL replanner and the
# Cartesian goal wrapper. Depends on core/ types only; no simulator. KDL, FCL and OMPL stay
# behind the public headers (which speak Eigen), so they link privately.
# (Debian's kdl_parser CMake config needs ROS 2's ament; the libraries themselves do not.)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
find_library(VFAS_PLANNER_KDL_PARSER_LIB kdl_parser REQUIRED)
find_library(VFAS_PLANNER_OROCOS_KDL_LIB orocos-kdl REQUIRED)

vfas_library(vfas_planner)
target_include_directories(vfas_planner SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(vfas_planner
  PUBLIC vfas_core Eigen3::Eigen
  PRIVATE fcl ${OMPL_LIBRARIES} ${VFAS_PLANNER_KDL_PARSER_LIB} ${VFAS_PLANNER_OROCOS_KDL_LIB}
          urdfdom::urdfdom_model)
