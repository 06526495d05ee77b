configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/version.h @ONLY)

add_executable(ats
  main.cpp
  calibrate_command.cpp
  output_file.cpp
  simulate_command.cpp
  tank_command.cpp
  table.cpp
)
target_include_directories(ats PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ats PRIVATE ats_model CLI11::CLI11 ats_warnings)
