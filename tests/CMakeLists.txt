find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers: the one tolerance helper and the warning guard (ARCHITECTURE.md §5.2, §5.6).
add_library(ats_test_support STATIC support/log_guard.cpp support/test_main.cpp)
target_include_directories(ats_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(ats_test_support PUBLIC ATS_CONFIG_DIR="${ATS_CONFIG_DIR}")
target_link_libraries(ats_test_support PUBLIC ats_model GTest::gtest PRIVATE ats_warnings)

# ats_add_test(<folder> <unit>...): one test executable per source folder, built from
# tests/<folder>/<unit>_test.cpp, each test registered with CTest.
function(ats_add_test folder)
  set(sources)
  foreach(unit IN LISTS ARGN)
    list(APPEND sources ${folder}/${unit}_test.cpp)
  endforeach()
  add_executable(${folder}_tests ${sources})
  target_link_libraries(${folder}_tests PRIVATE ats_test_support ats_warnings)
  gtest_discover_tests(${folder}_tests TEST_PREFIX "${folder}." DISCOVERY_TIMEOUT 60)
endfunction()

if(ATS_BUILD_TESTS)
  ats_add_test(model units gas geometry tank dormand_prince deployment case_file calibration
               json_reader)
  target_link_libraries(model_tests PRIVATE ats_model)
  ats_add_test(cli cli)
  target_compile_definitions(cli_tests PRIVATE ATS_CLI="$<TARGET_FILE:ats>")
  add_dependencies(cli_tests ats)
endif()

if(ATS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
