# The printable run report: QtGui only (QPainter, QPdfWriter; no widgets, no Qwt), so the headless
# `ats report --format pdf` renders with the GUI's renderer on the offscreen platform.
add_library(ats_run_report STATIC run_report.cpp)
target_include_directories(ats_run_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_run_report PUBLIC ats_rig Qt5::Gui PRIVATE ats_warnings)

# The Qt layer, as a library so the GUI tests drive the same widgets (ARCHITECTURE.md §3).
add_library(ats_gui STATIC
  display_units.cpp
  log_panel.cpp
  main_window.cpp
  model_bench.cpp
  plot.cpp
  result_view.cpp
  runs_browser.cpp
  runs_model.cpp
  screenshot_tour.cpp
  settings_page.cpp
  setup_form.cpp
  shot_screen.cpp
  shot_worker.cpp
  tank_page.cpp
)
set_target_properties(ats_gui PROPERTIES AUTOMOC ON)
target_include_directories(ats_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_gui PUBLIC ats_rig ats_db ats_analysis ats_daq ats_model ats_run_report
                                     Qt5::Widgets Qt5::Svg Qt5::PrintSupport Qt5::Concurrent
                                     Qwt::Qwt
                              PRIVATE ats_warnings)

add_executable(ats-gui main.cpp)
target_compile_definitions(ats-gui PRIVATE ATS_VERSION="${PROJECT_VERSION}"
                                           ATS_DEFAULT_RIG_FILE="${ATS_CONFIG_DIR}/sim.rig.json"
                                           ATS_DEFAULT_SETUP_FILE="${ATS_CONFIG_DIR}/bag_a_ats.setup.json"
                                           ATS_TANK_CURVE_FILE="${ATS_CONFIG_DIR}/tank/bag_a_synthetic.tank.csv")
target_link_libraries(ats-gui PRIVATE ats_gui ats_hardware ats_warnings)
