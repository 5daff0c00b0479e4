# vff_bench: timings of the right-hand side and of whole simulations (run it in a Release build).
add_executable(vff_bench bench_sim.cpp)
target_link_libraries(vff_bench PRIVATE vff::core vff::analysis vff_warnings)
target_compile_definitions(vff_bench PRIVATE VFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
