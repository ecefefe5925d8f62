# sweep::run_points_mpi under `mpirun --oversubscribe -n 3` on this machine (NEUROTILE_MPI only).
add_executable(sweep_mpi_points ${CMAKE_CURRENT_SOURCE_DIR}/sweep_mpi_points.cpp)
target_link_libraries(sweep_mpi_points PRIVATE neurotile_sweep_mpi fmt::fmt)

# mpirun refuses to start as root unless told (CI runs as root). In the sanitizer build
# LeakSanitizer finds OpenMPI's own allocations, kept until the process ends, in components it
# has unloaded by then (so no suppression can name them): leak checking is off for the ranks.
set(sweep_mpi_environment OMPI_ALLOW_RUN_AS_ROOT=set:1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=set:1
    ASAN_OPTIONS=string_append::detect_leaks=0)
foreach(case matches_serial killed_worker_keeps_finished_lines worker_exception_stops_job
             coordinator_error_before_points worker_error_before_points
             one_rank_of_a_larger_launch_refused)
  add_test(NAME sweep_mpi_${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_mpi_test.sh ${case}
                   $<TARGET_FILE:sweep_mpi_points> ${MPIEXEC_EXECUTABLE}
                   ${CMAKE_CURRENT_BINARY_DIR}/${case})
  set_tests_properties(sweep_mpi_${case} PROPERTIES TIMEOUT 120
                       ENVIRONMENT_MODIFICATION "${sweep_mpi_environment}")
endforeach()

# The sweep command itself over 3 ranks against one process (examples/sweep-tiny.json).
add_test(NAME sweep_mpi_neurotile_sweep_matches_one_process
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sweep_cli_mpi_test.sh $<TARGET_FILE:neurotile>
                 ${MPIEXEC_EXECUTABLE} ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_cli)
set_tests_properties(sweep_mpi_neurotile_sweep_matches_one_process PROPERTIES TIMEOUT 300
                     ENVIRONMENT_MODIFICATION "${sweep_mpi_environment}")
