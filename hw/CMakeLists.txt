# hw/: real and recorded backends behind core/'s ports. Recordings in the TUM RGB-D layout
# (always built), the safety layer (always built), and the live devices, each compiled only when
# CMake finds its library: librealsense2 (RealSense D405) and libfranka (Panda). Neither is a
# Debian package; docs/hardware.md says how to install them. No simulator here.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(realsense2 QUIET)
find_package(Franka QUIET)

vfas_library(vfas_hw)
target_link_libraries(vfas_hw PUBLIC vfas_core PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d yaml-cpp spdlog::spdlog)

# the live sources leave the globbed list unless their library was found
get_target_property(_hw_srcs vfas_hw SOURCES)
if(realsense2_FOUND)
  target_compile_definitions(vfas_hw PUBLIC VFAS_HAVE_REALSENSE)
  target_link_libraries(vfas_hw PRIVATE realsense2::realsense2)
  message(STATUS "vfas_hw: librealsense2 ${realsense2_VERSION} found, the RealSense source is built")
else()
  list(FILTER _hw_srcs EXCLUDE REGEX "/realsense_source\\.cc$")
  message(STATUS "vfas_hw: librealsense2 not found, backend 'live' has no camera (docs/hardware.md)")
endif()
if(Franka_FOUND)
  target_compile_definitions(vfas_hw PUBLIC VFAS_HAVE_FRANKA)
  target_link_libraries(vfas_hw PRIVATE Franka::Franka)
  message(STATUS "vfas_hw: libfranka ${Franka_VERSION} found, the Panda port is built")
else()
  list(FILTER _hw_srcs EXCLUDE REGEX "/franka_robot_port\\.cc$")
  message(STATUS "vfas_hw: libfranka not found, backend 'live' has no robot (docs/hardware.md)")
endif()
set_property(TARGET vfas_hw PROPERTY SOURCES ${_hw_srcs})
