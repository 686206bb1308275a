# twin/: the Bullet digital twin of the Panda, its objects and its EGL-rendered cameras.
# Bullet in double precision (Debian ships the *-float64 libraries for that): the finger
# contacts and the 1e-6 m kinematic checks benefit, and the cost is small.
set(VFAS_BULLET_LIBS BulletDynamics-float64 BulletCollision-float64 LinearMath-float64
    HACD-float64)
vfas_library(vfas_twin)
target_include_directories(vfas_twin SYSTEM PUBLIC ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
target_compile_definitions(vfas_twin PUBLIC BT_USE_DOUBLE_PRECISION)
target_link_libraries(vfas_twin
  PUBLIC vfas_core ${VFAS_BULLET_LIBS}
  PRIVATE OpenGL::EGL OpenGL::OpenGL urdfdom::urdfdom_model assimp::assimp spdlog::spdlog)
