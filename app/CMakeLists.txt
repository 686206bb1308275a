# app/: configuration loading, scenario runners and the `vfas` command line.
file(GLOB _app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER _app_srcs EXCLUDE REGEX "/main\\.cc$")
add_library(vfas_app ${_app_srcs})
target_include_directories(vfas_app PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vfas_app PRIVATE ${VFAS_WARNINGS})
target_compile_definitions(vfas_app PUBLIC VFAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VFAS_VERSION="${PROJECT_VERSION}")
target_link_libraries(vfas_app PUBLIC vfas_planner vfas_humansim vfas_twin vfas_hw vfas_core_learned yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog CLI11::CLI11)

add_executable(vfas main.cc)
target_compile_options(vfas PRIVATE ${VFAS_WARNINGS})
target_link_libraries(vfas PRIVATE vfas_app)
