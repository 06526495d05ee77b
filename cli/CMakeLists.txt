# The one choice of hardware, shared by both composition roots (ats and ats-gui).
add_library(ats_hardware STATIC backend_factory.cpp)
target_include_directories(ats_hardware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_hardware PUBLIC ats_rig ats_daq PRIVATE ats_daq_comedi ats_hw_sim ats_warnings)

configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/version.h @ONLY)

add_executable(ats
  main.cpp
  analyze_command.cpp
  calibrate_command.cpp
  daq_command.cpp
  output_file.cpp
  report_command.cpp
  runs_command.cpp
  shot_command.cpp
  simulate_command.cpp
  tank_command.cpp
  table.cpp
)
target_include_directories(ats PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(ats PRIVATE ATS_DEFAULT_RIG_FILE="${ATS_CONFIG_DIR}/sim.rig.json"
                                      ATS_DEFAULT_CASE_FILE="${ATS_CONFIG_DIR}/bag_a_ats.case.json"
                                      ATS_DEFAULT_SETUP_FILE="${ATS_CONFIG_DIR}/bag_a_ats.setup.json")
target_link_libraries(ats PRIVATE ats_model ats_daq ats_daq_comedi ats_hw_sim ats_db ats_analysis ats_rig ats_hardware
                                  ats_run_report
                                  CLI11::CLI11
                                  ats_warnings)
