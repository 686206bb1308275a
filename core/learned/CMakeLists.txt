# core/learned/: the learned grasp evaluator (libtorch). A library of its own so that only code
# that needs torch links it; it depends on vfas_core only. Its public headers
# learned_evaluator.h and evaluator_training.h are torch-free, so torch stays a private
# dependency: code that includes the torch-side headers (pointnet_model.h: the tests, the
# benchmark) links vfas_torch as well, and nothing else gets torch's compile flags.
find_package(Torch REQUIRED)
# Torch's imported targets are visible only in this folder; vfas_torch's users live elsewhere.
get_directory_property(_torch_targets IMPORTED_TARGETS)
foreach(_target IN LISTS _torch_targets)
  set_target_properties(${_target} PROPERTIES IMPORTED_GLOBAL TRUE)
endforeach()
# Debian's libtorch runs at::parallel_for on OpenMP, and parallel_for is a header template whose
# `#pragma omp parallel` is compiled into the caller: without -fopenmp here it silently runs on one
# thread (measured: the evaluator's 51-crop batch used one of the two cores).
find_package(OpenMP REQUIRED COMPONENTS CXX)
add_library(vfas_torch INTERFACE)
target_link_libraries(vfas_torch INTERFACE ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)

vfas_library(vfas_core_learned)
target_link_libraries(vfas_core_learned PUBLIC vfas_core PRIVATE vfas_torch nlohmann_json::nlohmann_json)
