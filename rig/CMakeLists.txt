add_library(ats_rig
  checklist.cpp
  report.cpp
  report_content.cpp
  rupture_detector.cpp
  run_channels.cpp
  shot_controller.cpp
  shot_products.cpp
  shot_setup.cpp
  storage_probe.cpp
)
target_include_directories(ats_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
# The version the stored products name (shot_products.h).
target_compile_definitions(ats_rig PUBLIC ATS_PROJECT_VERSION="${PROJECT_VERSION}")
target_link_libraries(ats_rig PUBLIC ats_daq ats_db ats_analysis ats_model
                              PRIVATE ats_warnings)
