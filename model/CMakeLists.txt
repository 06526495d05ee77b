add_library(ats_model
  calibration.cpp
  case_file.cpp
  deployment.cpp
  error.cpp
  gas.cpp
  geometry.cpp
  json_reader.cpp
  log.cpp
  simulation.cpp
  tank_curve.cpp
  tank_test.cpp
)
target_include_directories(ats_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_model
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE ats_warnings)
