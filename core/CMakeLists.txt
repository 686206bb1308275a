# core/: VFAS itself. Depends on nothing of ours and on no simulator.
find_package(PCL REQUIRED COMPONENTS common)
vfas_library(vfas_core)
target_include_directories(vfas_core SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(vfas_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} ${PCL_LIBRARIES})
add_subdirectory(learned)
