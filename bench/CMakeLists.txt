find_package(benchmark REQUIRED)

# One Google Benchmark executable per area: bench_<area> from bench_<area>.cc and any
# bench_<area>_*.cc beside it.
function(vfas_bench area)
  file(GLOB _parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_${area}_*.cc)
  add_executable(bench_${area} bench_${area}.cc ${_parts})
  target_compile_options(bench_${area} PRIVATE ${VFAS_WARNINGS})
  target_link_libraries(bench_${area} PRIVATE ${ARGN} benchmark::benchmark)
  target_compile_definitions(bench_${area} PRIVATE VFAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

vfas_bench(twin vfas_app)
vfas_bench(core vfas_core vfas_core_learned)
vfas_bench(evaluator vfas_core_learned vfas_torch)
vfas_bench(planner vfas_app)
