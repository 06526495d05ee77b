find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers: the one tolerance helper and the warning guard (ARCHITECTURE.md §5.2, §5.6).
add_library(ats_test_support STATIC support/log_guard.cpp support/test_main.cpp)
target_include_directories(ats_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(ats_test_support PUBLIC ATS_CONFIG_DIR="${ATS_CONFIG_DIR}")
target_link_libraries(ats_test_support PUBLIC ats_model GTest::gtest PRIVATE ats_warnings)

# ats_add_test(<folder> <unit>... [ENVIRONMENT <var=value>...]): one test executable per source
# folder, built from tests/<folder>/<unit>_test.cpp, each test registered with CTest and run with
# the given environment.
function(ats_add_test folder)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "ENVIRONMENT")
  set(sources)
  foreach(unit IN LISTS arg_UNPARSED_ARGUMENTS)
    list(APPEND sources ${folder}/${unit}_test.cpp)
  endforeach()
  add_executable(${folder}_tests ${sources})
  target_link_libraries(${folder}_tests PRIVATE ats_test_support ats_warnings)
  set(properties)
  if(arg_ENVIRONMENT)
    set(properties PROPERTIES ENVIRONMENT "${arg_ENVIRONMENT}")
  endif()
  gtest_discover_tests(${folder}_tests TEST_PREFIX "${folder}." DISCOVERY_TIMEOUT 60 ${properties})
endfunction()

if(ATS_BUILD_TESTS)
  ats_add_test(model units gas geometry tank dormand_prince deployment case_file calibration
               json_reader)
  target_link_libraries(model_tests PRIVATE ats_model)
  ats_add_test(daq scaling spsc_ring rig_file acquisition sim_conformance)
  target_link_libraries(daq_tests PRIVATE ats_daq ats_hw_sim)
  ats_add_test(hw_sim rig_simulator sim_backend)
  target_link_libraries(hw_sim_tests PRIVATE ats_hw_sim)
  # The real ComediBackend, linked against the real libcomedi.so.0 and run against the
  # stand-in through LD_LIBRARY_PATH (COMEDI.md §6.4 a). Bound at start-up (-z now) so a
  # function the stand-in lacks fails at once, not mid-test.
  ats_add_test(comedi comedi_backend comedi_conformance standin
               ENVIRONMENT "LD_LIBRARY_PATH=${ATS_STANDIN_DIR}")
  target_link_libraries(comedi_tests PRIVATE ats_daq_comedi ats_hw_sim PkgConfig::COMEDILIB dl)
  target_link_options(comedi_tests PRIVATE -Wl,-z,now)
  add_dependencies(comedi_tests comedi_standin)
  ats_add_test(db database run_store journal crash exchange acquisition_journal)
  target_link_libraries(db_tests PRIVATE ats_db ats_daq ats_hw_sim ats_rig)
  ats_add_test(analysis cfc_filter signal shot_analysis iso18571 prediction fit)
  target_link_libraries(analysis_tests PRIVATE ats_analysis ats_daq ats_hw_sim)
  ats_add_test(rig shot_setup checklist shot_products report report_content rupture_detector
               shot_controller shot_property)
  target_link_libraries(rig_tests PRIVATE ats_rig ats_hw_sim)
  ats_add_test(cli cli shot_cli report_pdf_cli)
  target_link_libraries(cli_tests PRIVATE ats_db ats_daq ats_hw_sim ats_rig)
  target_compile_definitions(cli_tests PRIVATE ATS_CLI="$<TARGET_FILE:ats>"
                                               ATS_STANDIN_DIR="${ATS_STANDIN_DIR}")
  add_dependencies(cli_tests ats comedi_standin)
  # The Qt GUI, offscreen (no display needed).
  ats_add_test(gui plot run_report display_units shot_screen runs_browser main_window tank_page
               model_bench settings_page
               ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
  target_link_libraries(gui_tests PRIVATE ats_gui ats_hw_sim Qt5::Test)
endif()

if(ATS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
