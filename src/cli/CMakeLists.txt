# The `vff` command: main.cpp dispatches to one file per subcommand (cmd_*.cpp).
add_executable(vff
  main.cpp
  scenario_args.cpp
  cmd_simulate.cpp
  cmd_certify.cpp
  cmd_roa.cpp
  cmd_tune.cpp
  cmd_margins.cpp)
target_link_libraries(vff PRIVATE vff::core vff::analysis vff::reports CLI11::CLI11 vff_warnings)
