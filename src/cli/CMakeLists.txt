# The `vff` command: main.cpp dispatches to one file per subcommand (cmd_*.cpp).
file(GLOB VFF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(vff ${VFF_CLI_SOURCES})
target_link_libraries(vff PRIVATE vff::core vff::analysis vff::reports CLI11::CLI11 vff_warnings)
