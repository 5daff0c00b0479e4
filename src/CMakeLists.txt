# vff::core — Lie groups, robot, vision, contact, control, closed loops, simulation, scenarios.
# Sources are listed, not globbed: a new file is a deliberate change to the build.
add_library(vff_core STATIC
  robot/chain.cpp
  robot/ik.cpp
  robot/urdf.cpp
  control/excitation.cpp
  vision/sampling.cpp
  closed_loop/loop_a.cpp
  closed_loop/loop_b.cpp
  closed_loop/loop_b_camera.cpp
  closed_loop/loop_b_double.cpp
  closed_loop/loop_b_ad.cpp
  closed_loop/loop_b_diag.cpp
  closed_loop/loop_b_sens.cpp
  closed_loop/metrics.cpp
  closed_loop/simulate.cpp
  sim/event.cpp
  sim/hybrid.cpp
  sim/saltation.cpp
  scenario/reader.cpp
  scenario/tree.cpp
  scenario/number.cpp
  scenario/read_plant.cpp
  scenario/read_controller.cpp
  scenario/read_run.cpp
  scenario/scenario.cpp
  scenario/echo.cpp
  scenario/override.cpp)
add_library(vff::core ALIAS vff_core)
target_include_directories(vff_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE vff_warnings yaml-cpp urdfdom::urdfdom_model
          SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
target_compile_definitions(vff_core PUBLIC VFF_VERSION="${PROJECT_VERSION}")

# GCC 12 at -O2/-O3 reports Eigen's SelfAdjointEigenSolver (EigenvaluesOnly) as reading its
# eigenvector storage uninitialised, once the solver is inlined into sigma_min_sq: a false
# positive inside Eigen (compute() writes the lower triangle and zeroes the rest before any
# read). Silenced for that one file, GCC only, outside Debug (Debug keeps every warning).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(robot/chain.cpp robot/urdf.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-Wno-maybe-uninitialized>")
endif()
