add_library(ats_db
  database.cpp
  journal.cpp
  run_record.cpp
  run_store.cpp
  schema.cpp
  sqlite.cpp
)
target_include_directories(ats_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_db PUBLIC ats_model Threads::Threads PRIVATE SQLite::SQLite3 ats_warnings)
