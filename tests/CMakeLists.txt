# One test program per source area (tests/<area>/test_*.cpp), registered with CTest by
# catch_discover_tests. tests/support holds shared matchers and finite-difference helpers.
# Per-test time limit: a Release test takes seconds; Debug builds with sanitizers run the same
# integrations 20-50x slower.
if(VFF_SANITIZE OR CMAKE_BUILD_TYPE STREQUAL "Debug")
  set(VFF_TEST_TIMEOUT 1800)
else()
  set(VFF_TEST_TIMEOUT 60)
endif()

file(GLOB VFF_TEST_AREAS LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area IN LISTS VFF_TEST_AREAS)
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${area} OR area STREQUAL "support" OR area STREQUAL "bench")
    continue()
  endif()
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/test_*.cpp)
  if(NOT srcs)
    continue()
  endif()
  add_executable(test_${area} ${srcs})
  target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${area} PRIVATE vff::core vff::analysis vff::reports Catch2::Catch2WithMain vff_warnings)
  target_compile_definitions(test_${area} PRIVATE
    VFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VFF_CLI="$<TARGET_FILE:vff>")
  add_dependencies(test_${area} vff)
  # A test that cannot run here (e.g. no headless browser) prints "VFF_SKIPPED: <reason>" and
  # passes; ctest then reports it as Skipped (Catch2 v2 has no skip of its own).
  # --warn NoTests: a CTest name that selects no Catch test fails instead of passing empty
  # (a ';' in a test name splits it into two CMake list items, each matching nothing: two
  # tests passed that way, unrun, until this was added).
  catch_discover_tests(test_${area} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} EXTRA_ARGS --warn NoTests
                       PROPERTIES TIMEOUT ${VFF_TEST_TIMEOUT} SKIP_REGULAR_EXPRESSION "VFF_SKIPPED: ")
endforeach()

# tests/stack: a smoke test of the installed Ipopt and CGAL themselves (not through vff).
if(TARGET test_stack)
  target_link_libraries(test_stack PRIVATE PkgConfig::IPOPT CGAL::CGAL)
  # GCC 12 at -O2/-O3 reports CGAL's is_simple_polygon (Polygon_2_algorithms_impl.h) as
  # reading the polygon uninitialised once Polygon_2::is_simple() is inlined: a false
  # positive inside CGAL. Silenced for this target, GCC only, outside Debug.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(test_stack PRIVATE $<$<NOT:$<CONFIG:Debug>>:-Wno-maybe-uninitialized>)
  endif()
endif()

# tests/robot: Orocos KDL as an independent dynamics oracle for URDF arms (test-only; no CMake
# target: DEPENDENCIES.md pitfall 10), its chains built with urdfdom.
if(TARGET test_robot)
  find_package(orocos_kdl REQUIRED)
  target_include_directories(test_robot SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(test_robot PRIVATE ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
endif()

# tests/reports: trajectory.mat read back with matio.
if(TARGET test_reports)
  target_link_libraries(test_reports PRIVATE PkgConfig::MATIO)
endif()

# tests/cluster: mpirun itself runs the MPI cases (skipped in a build without MPI).
if(TARGET test_cluster AND VFF_HAVE_MPI)
  target_compile_definitions(test_cluster PRIVATE VFF_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# tests/lint: the size limits (files ≤ 500 lines, functions ≤ 120) over src, analysis, reports, tests.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME "lint: no source file over 500 lines, no function over 120"
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/lint/check_sizes.py ${PROJECT_SOURCE_DIR})

if(VFF_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
