find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per source folder, from tests/<folder>/*_test.cc.
function(vfas_test_folder folder)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  if(NOT _srcs)
    return()
  endif()
  set(_target ${folder}_tests)
  add_executable(${_target} ${_srcs})
  target_compile_options(${_target} PRIVATE ${VFAS_WARNINGS})
  target_include_directories(${_target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${_target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${_target} PRIVATE VFAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${_target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

# the URDF test checks the model against KDL, the kinematics library the planner uses
# (Debian's kdl_parser CMake config needs ROS 2's ament; the library itself does not.)
find_library(VFAS_KDL_PARSER_LIB kdl_parser REQUIRED)
find_library(VFAS_OROCOS_KDL_LIB orocos-kdl REQUIRED)

vfas_test_folder(core vfas_core)
vfas_test_folder(core_learned vfas_core_learned vfas_torch)
vfas_test_folder(twin vfas_twin urdfdom::urdfdom_model ${VFAS_KDL_PARSER_LIB} ${VFAS_OROCOS_KDL_LIB})
vfas_test_folder(humansim vfas_humansim)
vfas_test_folder(hw vfas_hw vfas_twin)  # the record-and-replay test drives a twin episode
vfas_test_folder(planner vfas_planner vfas_humansim vfas_twin urdfdom::urdfdom_model ${VFAS_KDL_PARSER_LIB} ${VFAS_OROCOS_KDL_LIB})
vfas_test_folder(app vfas_app)
if(TARGET app_tests)
  add_dependencies(app_tests vfas)
  target_compile_definitions(app_tests PRIVATE VFAS_CLI="$<TARGET_FILE:vfas>")
endif()
