# vff::reports — renders results (CSV, JSON, HTML); no numerics here.
add_library(vff_reports STATIC
  certificate_figures.cpp
  certificate_json.cpp
  certificate_report.cpp
  figure.cpp
  figure_script.cpp
  html.cpp
  output.cpp
  roa_json.cpp
  roa_report.cpp
  run_json.cpp
  tune_json.cpp
  tune_report.cpp
  margins_json.cpp
  margins_report.cpp
  samples_file.cpp
  table.cpp
  table_h5.cpp
  table_mat.cpp
  trajectory_file.cpp)
add_library(vff::reports ALIAS vff_reports)
target_include_directories(vff_reports PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vff_reports PUBLIC vff::core vff::analysis PRIVATE vff_warnings PkgConfig::MATIO PkgConfig::HDF5)
