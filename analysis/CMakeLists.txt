# vff::analysis — certificate, region of attraction, gain tuning.
# Ipopt and CGAL each sit behind a plain interface (compile cost, DEPENDENCIES.md §4).
#
# vff::geometry — the one translation unit that includes CGAL (roa/geometry.hpp's
# implementation). An object library of its own so that CGAL's usage requirements
# (-frounding-math, its defines) reach that file only, not the tuning and estimator hot
# paths; its objects and CGAL's link libraries go into vff_analysis, which it calls back
# (the sweep's grid axes), hence objects rather than a second static library.
add_library(vff_geometry OBJECT roa/geometry_cgal.cpp)
add_library(vff::geometry ALIAS vff_geometry)
target_include_directories(vff_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_geometry PUBLIC vff::core PRIVATE vff_warnings CGAL::CGAL)

add_library(vff_analysis STATIC
  common/ipopt_status.cpp
  common/study.cpp
  common/progress.cpp
  certificate/options.cpp
  certificate/certificate.cpp
  certificate/checks.cpp
  certificate/convergence.cpp
  certificate/claims.cpp
  certificate/lemma1.cpp
  roa/estimator_point.cpp
  roa/estimator_search.cpp
  roa/estimator_refine.cpp
  roa/estimator_tracking.cpp
  roa/estimator_system.cpp
  roa/initial.cpp
  roa/label.cpp
  roa/grid.cpp
  roa/runner.cpp
  roa/samples.cpp
  roa/samples_io.cpp
  roa/progress.cpp
  roa/summary.cpp
  roa/sweep.cpp
  roa/region_sweep.cpp
  roa/sweep_dir.cpp
  tune/spec.cpp
  tune/tuned_loop.cpp
  tune/problem.cpp
  tune/evaluate.cpp
  tune/nlp.cpp
  tune/tune.cpp
  margins/parameter.cpp
  margins/margins.cpp
  proof/interval.cpp
  proof/estimator_box.cpp
  proof/estimator_structured.cpp
  proof/estimator_proof.cpp)
add_library(vff::analysis ALIAS vff_analysis)
target_include_directories(vff_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_analysis PUBLIC vff::core MPFI::MPFI PRIVATE vff_warnings PkgConfig::IPOPT vff::geometry)

# vff::cluster — roa/cluster.cpp, the one file that includes mpi.h, in an object library of
# its own: Ipopt's include path carries MUMPS's sequential stub /usr/include/mumps_seq/mpi.h,
# which must not shadow OpenMPI's header (with it, every rank thinks it is rank 0).
add_library(vff_cluster OBJECT roa/cluster.cpp)
target_include_directories(vff_cluster PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_cluster PRIVATE vff_warnings)
if(VFF_HAVE_MPI)
  # OMPI_SKIP_MPICXX: the C API only (OpenMPI's mpi.h would pull its deprecated C++ bindings).
  target_compile_definitions(vff_cluster PRIVATE VFF_HAVE_MPI OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  target_link_libraries(vff_cluster PUBLIC MPI::MPI_C)
endif()
target_link_libraries(vff_analysis PRIVATE vff_cluster)
