# vff_bench: timings of the right-hand side and of whole simulations (run it in a Release build).
add_executable(vff_bench bench_sim.cpp bench_cluster.cpp bench_output.cpp)
target_link_libraries(vff_bench PRIVATE vff::core vff::analysis vff::reports vff_warnings)
target_compile_definitions(vff_bench PRIVATE VFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VFF_CLI="$<TARGET_FILE:vff>")
add_dependencies(vff_bench vff)
if(VFF_HAVE_MPI)
  target_compile_definitions(vff_bench PRIVATE VFF_MPIEXEC="${MPIEXEC_EXECUTABLE}")  # --only cluster
endif()
