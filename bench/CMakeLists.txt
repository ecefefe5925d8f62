# Micro-benchmarks of the hot kernels and program steps (Google Benchmark; bench/README.md).
# Built with everything so CI compiles them; never run as a timed test: tests/CMakeLists.txt runs
# each benchmark once as a smoke test. bench/run.sh and bench/profile.sh measure the CLI's steps.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(neurotile_bench ${bench_sources})
target_link_libraries(neurotile_bench PRIVATE neurotile_compiler neurotile_sim neurotile_runtime
                      neurotile_ir benchmark::benchmark benchmark::benchmark_main)
