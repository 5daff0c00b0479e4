# vff::reports — renders results (CSV, JSON, HTML); no numerics here.
file(GLOB VFF_REPORTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(vff_reports STATIC ${VFF_REPORTS_SOURCES})
add_library(vff::reports ALIAS vff_reports)
target_include_directories(vff_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_reports PUBLIC vff::core vff::analysis PRIVATE vff_warnings)
