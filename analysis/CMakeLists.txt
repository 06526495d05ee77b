add_library(ats_analysis
  cfc_filter.cpp
  fit.cpp
  iso18571.cpp
  prediction.cpp
  shot_analysis.cpp
  signal.cpp
)
target_include_directories(ats_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_analysis PUBLIC ats_model PRIVATE ats_warnings)
