# vff::analysis — certificate, region of attraction, gain tuning (later issues).
# Ipopt and CGAL are linked here from the start so that the whole stack is proven;
# each sits behind a plain interface in one translation unit (compile cost, DEPENDENCIES.md §4).
file(GLOB VFF_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
add_library(vff_analysis STATIC ${VFF_ANALYSIS_SOURCES})
add_library(vff::analysis ALIAS vff_analysis)
target_include_directories(vff_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_analysis PUBLIC vff::core PRIVATE vff_warnings PkgConfig::IPOPT CGAL::CGAL)
