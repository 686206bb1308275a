find_package(benchmark REQUIRED)

# One Google Benchmark executable per area: bench_<area> from bench_<area>.cc.
function(vfas_bench area)
  add_executable(bench_${area} bench_${area}.cc)
  target_compile_options(bench_${area} PRIVATE ${VFAS_WARNINGS})
  target_link_libraries(bench_${area} PRIVATE ${ARGN} benchmark::benchmark)
  target_compile_definitions(bench_${area} PRIVATE VFAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

vfas_bench(twin vfas_app)
