cmake_minimum_required(VERSION 3.25)
project(neurotile VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(NEUROTILE_WERROR "Treat warnings as errors" ON)
option(NEUROTILE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NEUROTILE_TESTS "Build the tests" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
# g++ 12 reports -Wrestrict falsely on `"literal" + std::string` at -O2 (GCC PR 105329).
add_compile_options(-Wno-restrict)
if(NEUROTILE_WERROR)
  add_compile_options(-Werror)
endif()
if(NEUROTILE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)

# Source folders are globbed: adding a file to a folder adds it to that folder's library.
function(neurotile_library name)
  set(dirs ${ARGN})
  set(sources)
  foreach(dir IN LISTS dirs)
    file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${dir}/*.cpp)
    list(APPEND sources ${found})
  endforeach()
  if(NOT sources)
    file(WRITE ${CMAKE_BINARY_DIR}/generated/${name}_empty.cpp "// no sources yet\n")
    set(sources ${CMAKE_BINARY_DIR}/generated/${name}_empty.cpp)
  endif()
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
endfunction()

# Dependencies point one way: ir <- runtime <- compiler, runtime <- sim, all <- tools.
neurotile_library(neurotile_ir ir)
target_link_libraries(neurotile_ir PUBLIC Eigen3::Eigen fmt::fmt)

neurotile_library(neurotile_runtime runtime)
target_link_libraries(neurotile_runtime PUBLIC neurotile_ir nlohmann_json::nlohmann_json PNG::PNG)

neurotile_library(neurotile_compiler compiler)
target_link_libraries(neurotile_compiler PUBLIC neurotile_runtime neurotile_ir nlohmann_json::nlohmann_json)

file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/*.cpp)
add_executable(neurotile ${tool_sources})
target_link_libraries(neurotile PRIVATE neurotile_compiler neurotile_runtime neurotile_ir CLI11::CLI11 Threads::Threads)
target_compile_definitions(neurotile PRIVATE NEUROTILE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(NEUROTILE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
