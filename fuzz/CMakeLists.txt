# In-process fuzzing of every reader (docs/reliability.md). One target per file fuzz/<name>_fuzz.cpp
# defining LLVMFuzzerTestOneInput; each is one neurotile_fuzz_target line below, naming the
# libraries it reads with.
#
# Under -DNEUROTILE_FUZZ=ON (clang) each becomes the libFuzzer executable <name>_fuzz, which
# tools/fuzz.sh runs. In the normal build it becomes fuzz_replay_<name> (the same file with
# replay_main.cpp), and ctest replays through it the checked-in inputs of every finding,
# fuzz/regressions/<name>/, and the seeds fuzz_make_seeds writes, so both run in the default suite
# and under the sanitizers in CI.

# What every target may use: an input as a file (scratch_file.h), for readers that take a path,
# and the refusal note (refusal.h).
add_library(neurotile_fuzz_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/scratch_file.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/refusal.cpp)
target_include_directories(neurotile_fuzz_support PUBLIC ${CMAKE_SOURCE_DIR})

# The seeds: fuzz_make_seeds OUT writes OUT/<name>/ for every target with a seeds/<name>_seeds.cpp,
# each from the project's own writers (nothing is checked in as a blob).
file(GLOB seed_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/*.cpp)
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp ${seed_sources})
target_link_libraries(fuzz_make_seeds PRIVATE neurotile_compiler neurotile_input neurotile_runtime
                      neurotile_ir)
target_compile_definitions(fuzz_make_seeds PRIVATE NEUROTILE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set(fuzz_seeds_dir ${CMAKE_BINARY_DIR}/fuzz-seeds)
# The nir seeds are written with HDF5 (seeds/nir_writer.cpp). The ntb seeds are compiled by the
# compile driver, which the fuzz build's neurotile_compiler (compiler/frontend only) lacks: there
# fuzz_make_seeds links the rest of the compiler, built for it alone.
target_link_libraries(fuzz_make_seeds PRIVATE hdf5::hdf5)
if(NEUROTILE_FUZZ)
  neurotile_library(neurotile_fuzz_seed_compiler
                    compiler/codegen compiler/driver compiler/mapping compiler/passes)
  target_link_libraries(neurotile_fuzz_seed_compiler PUBLIC neurotile_compiler ${METIS_LIBRARY})
  target_include_directories(neurotile_fuzz_seed_compiler PRIVATE ${METIS_INCLUDE_DIR})
  target_link_libraries(fuzz_make_seeds PRIVATE neurotile_fuzz_seed_compiler)
endif()

if(NOT NEUROTILE_FUZZ)
  add_test(NAME fuzz_seeds COMMAND fuzz_make_seeds ${fuzz_seeds_dir})
  set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)
endif()

function(neurotile_fuzz_target name)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  if(NEUROTILE_FUZZ)
    add_executable(${name}_fuzz ${source})
    target_link_libraries(${name}_fuzz PRIVATE neurotile_fuzz_support ${ARGN})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_targets ${name}_fuzz)
    return()
  endif()
  add_executable(fuzz_replay_${name} ${source} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
  target_link_libraries(fuzz_replay_${name} PRIVATE neurotile_fuzz_support ${ARGN})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(EXISTS ${regressions})
    add_test(NAME fuzz_${name}_regressions_are_refused_cleanly
             COMMAND fuzz_replay_${name} ${regressions})
  endif()
  add_test(NAME fuzz_${name}_seeds_are_read_cleanly
           COMMAND fuzz_replay_${name} ${fuzz_seeds_dir}/${name})
  set_tests_properties(fuzz_${name}_seeds_are_read_cleanly PROPERTIES FIXTURES_REQUIRED fuzz_seeds)
endfunction()

# A replay that would test nothing fails: a missing folder is an error, not an empty pass (the
# replay of the npy target, defined below).
if(NOT NEUROTILE_FUZZ)
  add_test(NAME fuzz_replay_fails_on_a_missing_folder
           COMMAND fuzz_replay_npy ${CMAKE_CURRENT_SOURCE_DIR}/regressions/no-such-target)
  set_tests_properties(fuzz_replay_fails_on_a_missing_folder PROPERTIES WILL_FAIL TRUE)
endif()

# Every libFuzzer executable: `cmake --build build-fuzz --target fuzz_targets`.
if(NEUROTILE_FUZZ)
  add_custom_target(fuzz_targets ALL)
  add_dependencies(fuzz_targets fuzz_make_seeds)
endif()

neurotile_fuzz_target(safetensors neurotile_compiler)
neurotile_fuzz_target(hw_profile neurotile_runtime)
neurotile_fuzz_target(model_config neurotile_compiler)
neurotile_fuzz_target(observation neurotile_input)
neurotile_fuzz_target(image neurotile_input)
neurotile_fuzz_target(npy neurotile_input)
neurotile_fuzz_target(vocabulary neurotile_input)
neurotile_fuzz_target(pt neurotile_compiler PkgConfig::LIBZIP)
neurotile_fuzz_target(ntb neurotile_runtime)
neurotile_fuzz_target(nir neurotile_compiler hdf5::hdf5)
