cmake_minimum_required(VERSION 3.20)
project(vff VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VFF_WERROR "Treat warnings in vff's own code as errors" OFF)
option(VFF_SANITIZE "Build with -fsanitize=address,undefined (use with Debug)" OFF)
option(VFF_BUILD_TESTS "Build the Catch2 test suite" ON)
option(VFF_BUILD_BENCH "Build the benchmark program" ON)
option(VFF_WITH_MPI "Run vff roa sweep across MPI ranks when OpenMPI is found (docs/cluster.md)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(CGAL 5.5 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(urdfdom REQUIRED)  # robot.kind urdf (targets urdfdom::urdfdom_model, no version file)
# MPFI (rigorous interval arithmetic on MPFR, the proven estimator level): Debian ships no
# CMake or pkg-config file for it, so its header and library are found directly.
pkg_check_modules(MPFR REQUIRED IMPORTED_TARGET mpfr)
# --format mat|h5 (reports/table_*.cpp): matio and the serial HDF5 it is built on. Not the
# pkg-config name hdf5, which is Debian's OpenMPI build: two HDF5s in one process would clash.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
find_path(MPFI_INCLUDE_DIR mpfi.h REQUIRED)
find_library(MPFI_LIBRARY mpfi REQUIRED)
add_library(MPFI::MPFI INTERFACE IMPORTED)
target_include_directories(MPFI::MPFI INTERFACE ${MPFI_INCLUDE_DIR})
target_link_libraries(MPFI::MPFI INTERFACE ${MPFI_LIBRARY} PkgConfig::MPFR)

# OpenMPI (optional): `mpirun -n N vff roa sweep …` (docs/cluster.md). Without it, or with
# VFF_WITH_MPI=OFF, vff runs on one process and the MPI tests are not registered.
if(VFF_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()
set(VFF_HAVE_MPI ${MPI_C_FOUND})
if(VFF_HAVE_MPI)
  message(STATUS "vff: MPI sweeps on (MPI ${MPI_C_VERSION})")
else()
  message(STATUS "vff: MPI sweeps off (no MPI found or VFF_WITH_MPI=OFF)")
endif()

add_library(vff_warnings INTERFACE)
target_compile_options(vff_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${VFF_WERROR}>:-Werror>)
if(VFF_SANITIZE)
  target_compile_options(vff_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(vff_warnings INTERFACE -fsanitize=address,undefined)
endif()
# Debug builds start every Eigen matrix as NaN, so a read before a write shows.
target_compile_definitions(vff_warnings INTERFACE $<$<CONFIG:Debug>:EIGEN_INITIALIZE_MATRICES_BY_NAN>)

add_subdirectory(src)
add_subdirectory(analysis)
add_subdirectory(reports)
add_subdirectory(src/cli)

if(VFF_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  enable_testing()
  add_subdirectory(tests)
endif()
