pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

add_library(ats_db
  atomic_output.cpp
  database.cpp
  exchange_common.cpp
  exchange_csv.cpp
  exchange_mme.cpp
  journal.cpp
  mme_codes.cpp
  mme_import.cpp
  mme_text.cpp
  run_record.cpp
  run_store.cpp
  schema.cpp
  sqlite.cpp
  zip_archive.cpp
)
target_include_directories(ats_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ats_db PUBLIC ats_model Threads::Threads
                             PRIVATE SQLite::SQLite3 PkgConfig::LIBZIP ats_warnings)
