# vff::core — Lie groups, robot, vision, contact, control, closed loops, simulation, scenarios.
file(GLOB VFF_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/lie/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/robot/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/vision/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/contact/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/control/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cpp)
add_library(vff_core STATIC ${VFF_CORE_SOURCES})
add_library(vff::core ALIAS vff_core)
target_include_directories(vff_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE vff_warnings yaml-cpp
          SUNDIALS::cvodes SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
target_compile_definitions(vff_core PUBLIC VFF_VERSION="${PROJECT_VERSION}")
