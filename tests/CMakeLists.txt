find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per source folder; every *_test.cpp below it belongs to it.
function(neurotile_test_suite name dir)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/test_paths.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    NEUROTILE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    NEUROTILE_BINARY="$<TARGET_FILE:neurotile>")
  add_dependencies(${name} neurotile)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

neurotile_test_suite(ir_tests ir neurotile_ir)
neurotile_test_suite(runtime_tests runtime neurotile_runtime)
neurotile_test_suite(compiler_tests compiler neurotile_compiler)
neurotile_test_suite(tools_tests tools neurotile_compiler)
