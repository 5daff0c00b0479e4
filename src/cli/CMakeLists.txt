add_executable(vff main.cpp)
target_link_libraries(vff PRIVATE vff::core vff::analysis vff::reports CLI11::CLI11 vff_warnings)
