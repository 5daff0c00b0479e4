# libFuzzer targets (issue 12), a project of their own, built with clang and ASan+UBSan:
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz -j2
#   build-fuzz/fuzz_scenario -max_total_time=60 <corpus copy> tests/fuzz/corpus/scenario
# Only the sources the two targets need are compiled (listed, not globbed):
#   fuzz_scenario  the scenario loader from a byte string (load_scenario_string)
#   fuzz_samples   the samples.csv reader, the merge and the resume of a sweep
# Run both as .ci/fuzz does (bounded, seeded with tests/fuzz/corpus/<target>/: the named seeds
# and what the 30-minute runs grew, merged in with -merge=1, so only inputs that add coverage;
# findings: tests/fuzz/crashes/).
cmake_minimum_required(VERSION 3.20)
project(vff_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(urdfdom REQUIRED)  # robot.kind urdf: a fuzzed scenario may name any file

get_filename_component(VFF_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(VFF_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# The loader and what it builds a Model with.
add_library(vff_fuzz_scenario_lib STATIC
  ${VFF_ROOT}/src/scenario/reader.cpp
  ${VFF_ROOT}/src/scenario/tree.cpp
  ${VFF_ROOT}/src/scenario/number.cpp
  ${VFF_ROOT}/src/scenario/read_plant.cpp
  ${VFF_ROOT}/src/scenario/read_controller.cpp
  ${VFF_ROOT}/src/scenario/read_run.cpp
  ${VFF_ROOT}/analysis/common/study.cpp
  ${VFF_ROOT}/analysis/certificate/options.cpp
  ${VFF_ROOT}/analysis/tune/spec.cpp
  ${VFF_ROOT}/src/scenario/scenario.cpp
  ${VFF_ROOT}/src/scenario/echo.cpp
  ${VFF_ROOT}/src/scenario/override.cpp
  ${VFF_ROOT}/src/robot/chain.cpp
  ${VFF_ROOT}/src/robot/ik.cpp
  ${VFF_ROOT}/src/robot/urdf.cpp
  ${VFF_ROOT}/src/control/excitation.cpp)
target_link_libraries(vff_fuzz_scenario_lib PUBLIC urdfdom::urdfdom_model)
# The samples.csv codec and the sweep engine (no closed loop: the harness's runner is trivial).
add_library(vff_fuzz_samples_lib STATIC
  ${VFF_ROOT}/src/scenario/number.cpp
  ${VFF_ROOT}/src/sim/event.cpp
  ${VFF_ROOT}/analysis/roa/grid.cpp
  ${VFF_ROOT}/analysis/roa/label.cpp
  ${VFF_ROOT}/analysis/roa/samples.cpp
  ${VFF_ROOT}/analysis/roa/samples_io.cpp
  ${VFF_ROOT}/analysis/common/progress.cpp
  ${VFF_ROOT}/analysis/roa/progress.cpp
  ${VFF_ROOT}/analysis/roa/sweep.cpp
  ${VFF_ROOT}/analysis/roa/cluster.cpp)  # without VFF_HAVE_MPI: one process
foreach(lib vff_fuzz_scenario_lib vff_fuzz_samples_lib)
  target_include_directories(${lib} PUBLIC ${VFF_ROOT}/src ${VFF_ROOT}/analysis)
  target_compile_options(${lib} PUBLIC ${VFF_FUZZ_FLAGS} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(${lib} PUBLIC -fsanitize=address,undefined)
  target_link_libraries(${lib} PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp)
  target_compile_definitions(${lib} PUBLIC VFF_VERSION="fuzz")
endforeach()

add_executable(fuzz_scenario fuzz_scenario.cpp)
target_link_libraries(fuzz_scenario PRIVATE vff_fuzz_scenario_lib)
add_executable(fuzz_samples fuzz_samples.cpp)
target_link_libraries(fuzz_samples PRIVATE vff_fuzz_samples_lib)
foreach(t fuzz_scenario fuzz_samples)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer -Wall -Wextra)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
