# The `vff` command: main.cpp dispatches to one file per subcommand (cmd_*.cpp).
add_executable(vff
  main.cpp
  scenario_args.cpp
  cmd_simulate.cpp
  cmd_certify.cpp
  cmd_roa.cpp
  cmd_tune.cpp
  cmd_margins.cpp
  cmd_help.cpp
  cmd_findings.cpp)
target_link_libraries(vff PRIVATE vff::core vff::analysis vff::reports CLI11::CLI11 vff_warnings)

# `vff --version` names the git revision of the checkout it was built from (revision.cmake,
# run at every build; revision.hpp changes only with the revision).
add_custom_target(vff_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/revision.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/revision.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/revision.hpp
  COMMENT "vff: git revision")
add_dependencies(vff vff_revision)
target_include_directories(vff PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
