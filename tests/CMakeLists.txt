find_package(GTest REQUIRED)
include(GoogleTest)

# The NIR test corpus tests/nir/nir_corpus.py writes (the fixture nir_corpus below).
set(nir_corpus_dir ${CMAKE_BINARY_DIR}/nir_corpus)
# The .pt files tests/compiler/frontend/pt/write_pt_files.py writes (the fixture pt_files below).
set(pt_files_dir ${CMAKE_BINARY_DIR}/pt_files)

# One test binary per source folder; every .cpp below it (tests and their helpers) belongs to it.
function(neurotile_test_suite name dir)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/test_paths.cpp
                 ${CMAKE_CURRENT_SOURCE_DIR}/testing.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} nlohmann_json::nlohmann_json GTest::gtest
                        GTest::gtest_main)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/test_paths.cpp TARGET_DIRECTORY ${name}
    PROPERTIES COMPILE_DEFINITIONS
    "NEUROTILE_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\";NEUROTILE_BINARY=\"$<TARGET_FILE:neurotile>\";NEUROTILE_NIR_CORPUS=\"${nir_corpus_dir}\";$<$<BOOL:${NEUROTILE_SANITIZE}>:NEUROTILE_SANITIZED>")
  if(name STREQUAL "tools_tests")
    add_dependencies(${name} neurotile)  # they run the CLI
  endif()
  # Suites named Nir* read the NIR corpus, so they require its fixture (nir_corpus below); suites
  # named Pt* read the .pt files of the fixture pt_files.
  gtest_discover_tests(${name} TEST_FILTER "-Nir*:Pt*" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  gtest_discover_tests(${name} TEST_FILTER "Nir*" DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED nir_corpus)
  gtest_discover_tests(${name} TEST_FILTER "Pt*" DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED pt_files
                       ENVIRONMENT NEUROTILE_PT_FILES=${pt_files_dir})
endfunction()

neurotile_test_suite(ir_tests ir neurotile_ir)
neurotile_test_suite(runtime_tests runtime neurotile_runtime neurotile_compiler)
neurotile_test_suite(input_tests input neurotile_input)
neurotile_test_suite(compiler_tests compiler neurotile_compiler)
neurotile_test_suite(sim_tests sim neurotile_sim neurotile_compiler)
neurotile_test_suite(tools_tests tools neurotile_compiler)
# The tiny model in fixed-point form, shared by the binary and the simulator tests.
target_sources(runtime_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tiny_model.cpp)
target_sources(sim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tiny_model.cpp)
# A graph with an input spike train and its binary, shared by the simulator and the CLI tests.
target_sources(sim_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/spike_train_net.cpp)
target_sources(tools_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/spike_train_net.cpp)
# The .pt files of write_pt_files.py, for the CLI tests of PyTorch checkpoints.
target_sources(tools_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/compiler/frontend/pt/pt_files.cpp)
# The sweep's spec, point sets, Pareto front, results file and figure levels, tested without
# the CLI.
target_sources(tools_tests PRIVATE ${CMAKE_SOURCE_DIR}/tools/sweep/sweep_spec.cpp
               ${CMAKE_SOURCE_DIR}/tools/sweep/pareto.cpp ${CMAKE_SOURCE_DIR}/tools/sweep/results_file.cpp
               ${CMAKE_SOURCE_DIR}/tools/sweep/figure_level.cpp)

# An op registry record that leaves a field out does not compile; the same record complete does.
set(op_record ${CMAKE_CURRENT_SOURCE_DIR}/ir/compile_checks/op_record.cc)
add_test(NAME op_registry_complete_record_compiles
         COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${CMAKE_SOURCE_DIR}
                 -DNEUROTILE_COMPLETE_RECORD ${op_record})
add_test(NAME op_registry_record_missing_a_field_does_not_compile
         COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${CMAKE_SOURCE_DIR} ${op_record})
# Passes when the compiler's refusal names the missing field's type.
set_tests_properties(op_registry_record_missing_a_field_does_not_compile PROPERTIES
                     PASS_REGULAR_EXPRESSION "Given<ir::ScaleFlow>")

# The paper-sized synthetic libero checkpoint (seed 1, fused SIE form), made once for the tests
# that read it (a ctest fixture: selecting one of them runs this first) and removed after them.
set(libero_seed1 ${CMAKE_CURRENT_BINARY_DIR}/libero-seed1.safetensors)
add_test(NAME libero_checkpoint_seed1
         COMMAND $<TARGET_FILE:neurotile> init-checkpoint --model libero --seed 1 --sie-form fused
                 -o ${libero_seed1})
add_test(NAME libero_checkpoint_seed1_removed COMMAND ${CMAKE_COMMAND} -E rm -f ${libero_seed1})
set_tests_properties(libero_checkpoint_seed1 PROPERTIES FIXTURES_SETUP libero_seed1
                     LABELS heavy TIMEOUT 900 COST 40)
set_tests_properties(libero_checkpoint_seed1_removed PROPERTIES FIXTURES_CLEANUP libero_seed1
                     LABELS heavy)

# The simulator bit for bit against the fixed-point interpreter on the paper-sized model.
add_test(NAME simulate_libero_bit_exact
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim/libero_bit_exact.sh $<TARGET_FILE:neurotile>
                 ${libero_seed1} ${CMAKE_CURRENT_BINARY_DIR}/libero-bit-exact)
# COST: ctest starts the costliest tests first, so the longest ones are not left to the end of a
# parallel run; figures from a measured run (seconds), used until ctest has its own.
set_tests_properties(simulate_libero_bit_exact PROPERTIES LABELS heavy TIMEOUT 1800 COST 90
                     FIXTURES_REQUIRED libero_seed1)

# The PyTorch twin's own tests, and the twin against the float interpreter (models/torch/).
find_program(DEBIAN_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(DEBIAN_PYTHON)
  add_test(NAME torch_twin_unittests
           COMMAND ${DEBIAN_PYTHON} -m unittest discover -s ${CMAKE_SOURCE_DIR}/models/torch/tests)
  set(cross_check ${DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/models/torch/cross_check.py
      --neurotile $<TARGET_FILE:neurotile>)
  foreach(seed 1 2 3)
    add_test(NAME torch_cross_check_tiny_f64_seed${seed}
             COMMAND ${cross_check} --model tiny --seed ${seed} --precision f64)
  endforeach()
  add_test(NAME torch_cross_check_tiny_f32_teacher_forced
           COMMAND ${cross_check} --model tiny --seed 1 --precision f32)
  # The checkpoint init-checkpoint --model libero --seed 1 --sie-form fused writes (the fixture).
  add_test(NAME torch_cross_check_libero_f64
           COMMAND ${cross_check} --model libero --seed 1 --precision f64 --sie-form fused
                   --checkpoint ${libero_seed1})
  set_tests_properties(torch_cross_check_libero_f64 PROPERTIES FIXTURES_REQUIRED libero_seed1
                       COST 50)
  add_test(NAME torch_cross_check_libero_f32_teacher_forced
           COMMAND ${cross_check} --model libero --seed 2 --precision f32 --sie-form fused)
  set_tests_properties(torch_cross_check_libero_f64 torch_cross_check_libero_f32_teacher_forced
                       PROPERTIES LABELS heavy TIMEOUT 1200)
  set_tests_properties(torch_cross_check_libero_f32_teacher_forced PROPERTIES COST 50)
  set_tests_properties(torch_twin_unittests PROPERTIES TIMEOUT 600)
  # models/torch/fixed_point_file.py on the file `compile --export-quant` writes for tiny (the
  # twin's unit tests skip that part: they run without the CLI).
  add_test(NAME torch_fixed_point_file
           COMMAND ${DEBIAN_PYTHON} -m unittest discover -s ${CMAKE_SOURCE_DIR}/models/torch/tests
                   -p test_fixed_point_file.py)
  set_tests_properties(torch_fixed_point_file PROPERTIES
                       ENVIRONMENT "NEUROTILE_BINARY=$<TARGET_FILE:neurotile>;OPENBLAS_NUM_THREADS=1")
  # One BLAS thread per test (OpenBLAS, tools/setup.sh): `ctest -j2` already runs two tests on the
  # two cores, and a twin's numbers then do not depend on the machine's core count.
  # The fixed-point twin (models/torch/fixed_point.py) against the fixed-point interpreter, bit
  # for bit: every value of tiny at each weight width on three observations, and libero's
  # neuron layers and actions on one.
  set(fixed_point_check ${DEBIAN_PYTHON} ${CMAKE_SOURCE_DIR}/models/torch/fixed_point_check.py
      --neurotile $<TARGET_FILE:neurotile>)
  foreach(bits 4 8 16)
    add_test(NAME torch_fixed_point_tiny_w${bits}
             COMMAND ${fixed_point_check} --model tiny --weight-bits ${bits} --seeds 1,2,3
                     --values all)
  endforeach()
  # The differentiable fixed-point forward (models/torch/qat.py) on tiny's 8-bit export: equal
  # to the exact twin, gradients on every weight, a few Adam steps lowering the distillation loss;
  # and compile --import-quant of a fine-tuned export: its codes in the binary, the simulator, the
  # interpreter and the twin bit-exact, a changed threshold refused.
  add_test(NAME torch_qat_tiny
           COMMAND ${DEBIAN_PYTHON} -m unittest discover -s ${CMAKE_SOURCE_DIR}/models/torch/tests
                   -p test_qat.py)
  set_tests_properties(torch_qat_tiny PROPERTIES
                       ENVIRONMENT "NEUROTILE_BINARY=$<TARGET_FILE:neurotile>;OPENBLAS_NUM_THREADS=1"
                       COST 15)
  add_test(NAME torch_fixed_point_libero
           COMMAND ${fixed_point_check} --checkpoint ${libero_seed1} --seeds 1)
  set_tests_properties(torch_fixed_point_libero PROPERTIES FIXTURES_REQUIRED libero_seed1
                       LABELS heavy TIMEOUT 1800 COST 60)
  set_tests_properties(torch_twin_unittests torch_cross_check_tiny_f64_seed1
                       torch_cross_check_tiny_f64_seed2 torch_cross_check_tiny_f64_seed3
                       torch_cross_check_tiny_f32_teacher_forced torch_cross_check_libero_f64
                       torch_cross_check_libero_f32_teacher_forced torch_fixed_point_tiny_w4
                       torch_fixed_point_tiny_w8 torch_fixed_point_tiny_w16
                       torch_fixed_point_libero
                       PROPERTIES ENVIRONMENT OPENBLAS_NUM_THREADS=1)
endif()

# NIR import (tests/nir/): the NumPy reference of the discretisation against analytic solutions
# and direct loops; the CLI end to end on the NIR corpus and the examples against that
# reference; the committed examples against the script that writes them. The last two need
# python3-h5py and are skipped (exit 77), saying so, without it.
if(DEBIAN_PYTHON)
  add_test(NAME nir_reference_matches_analytic_solutions_and_direct_loops
           COMMAND ${DEBIAN_PYTHON} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/nir
                   -p nir_reference_test.py)
  add_test(NAME nir_end_to_end_cli_matches_the_reference
           COMMAND ${DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/nir/nir_end_to_end_test.py
                   --neurotile $<TARGET_FILE:neurotile>
                   --work ${CMAKE_CURRENT_BINARY_DIR}/nir-end-to-end)
  add_test(NAME nir_examples_equal_what_their_script_writes
           COMMAND ${DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/nir/examples_test.py)
  set_tests_properties(nir_reference_matches_analytic_solutions_and_direct_loops
                       nir_end_to_end_cli_matches_the_reference
                       nir_examples_equal_what_their_script_writes
                       PROPERTIES LABELS nir SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# The layering of docs/architecture.md on this source tree, and the check itself failing on fake
# trees that break it (tools/check_layers.py).
find_program(NEUROTILE_PYTHON3 NAMES python3 REQUIRED)
add_test(NAME layering_check
         COMMAND ${NEUROTILE_PYTHON3} ${CMAKE_SOURCE_DIR}/tools/check_layers.py ${CMAKE_SOURCE_DIR})
add_test(NAME layering_check_fails_on_trees_against_the_layers
         COMMAND ${NEUROTILE_PYTHON3} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/tools
                 -p check_layers_test.py)

# The NIR test corpus, written once (h5py: Debian's python3, as for the torch twin) before the
# suites named Nir* that read it; without python3-h5py it exits 77, is reported skipped, and
# those tests skip naming the package.
set(nir_corpus_python ${NEUROTILE_PYTHON3})
if(DEBIAN_PYTHON)
  set(nir_corpus_python ${DEBIAN_PYTHON})
endif()
add_test(NAME nir_corpus
         COMMAND ${nir_corpus_python} ${CMAKE_CURRENT_SOURCE_DIR}/nir/nir_corpus.py ${nir_corpus_dir})
set_tests_properties(nir_corpus PROPERTIES FIXTURES_SETUP nir_corpus SKIP_RETURN_CODE 77)

# The .pt reader's files (torch.save of Debian's python3-torch, and hostile ones by hand), written
# once before the suites named Pt*; without torch it exits 77, and those tests skip naming it.
add_test(NAME pt_files
         COMMAND ${nir_corpus_python}
                 ${CMAKE_CURRENT_SOURCE_DIR}/compiler/frontend/pt/write_pt_files.py ${pt_files_dir})
set_tests_properties(pt_files PROPERTIES FIXTURES_SETUP pt_files SKIP_RETURN_CODE 77 TIMEOUT 300)

# `cmake --install` into a temporary prefix; the installed CLI runs from another directory.
add_test(NAME installed_cli_runs_outside_the_build_tree
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/install_test.sh ${CMAKE_COMMAND}
                 ${CMAKE_BINARY_DIR} ${PROJECT_VERSION})
set_tests_properties(installed_cli_runs_outside_the_build_tree PROPERTIES TIMEOUT 600)

# The micro-benchmarks of bench/ each run once, only to prove they run (no timing is checked),
# and bench/run.sh --quick on the tiny model prints every step and column.
add_test(NAME bench_micro_benchmarks_each_run_once
         COMMAND $<TARGET_FILE:neurotile_bench> --benchmark_min_time=0.0001)
# A benchmark that cannot run its kernel reports an error instead of a time: that fails the test.
set_tests_properties(bench_micro_benchmarks_each_run_once PROPERTIES
                     FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")
add_test(NAME bench_run_quick_prints_every_step_and_column
         COMMAND ${NEUROTILE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/bench/run_quick_test.py
                 ${CMAKE_SOURCE_DIR}/bench/run.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/bench-run-quick)
# bench/nir_fc.sh --quick: a small NIR network through compile and simulate on both profiles
# (h5py: Debian's python3, as for the NIR corpus; skipped without it).
add_test(NAME bench_nir_fc_quick_prints_every_profile_and_figure
         COMMAND ${nir_corpus_python} ${CMAKE_CURRENT_SOURCE_DIR}/bench/nir_fc_quick_test.py
                 ${CMAKE_SOURCE_DIR}/bench/nir_fc.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/bench-nir-fc-quick)
set_tests_properties(bench_micro_benchmarks_each_run_once
                     bench_run_quick_prints_every_step_and_column
                     bench_nir_fc_quick_prints_every_profile_and_figure
                     PROPERTIES LABELS bench TIMEOUT 600)
set_tests_properties(bench_nir_fc_quick_prints_every_profile_and_figure PROPERTIES
                     SKIP_RETURN_CODE 77)

# A sweep's points over the ranks of an MPI job (tools/sweep/mpi_runner.h).
if(NEUROTILE_MPI)
  add_subdirectory(sweep_mpi)
endif()
