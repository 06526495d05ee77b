# The comedilib stand-in (README.md): a libcomedi.so.0 with the real library's version nodes that
# serves the simulated rig of $ATS_COMEDI_STANDIN_RIG, so a program linked against the real
# -lcomedi runs against it unchanged with LD_LIBRARY_PATH=${ATS_STANDIN_DIR}.
add_library(comedi_standin SHARED
  bench.cpp
  board.cpp
  calibration.cpp
  comedi_api.cpp
  errors.cpp
  stream.cpp
)
set(ATS_STANDIN_VERSION_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/comedi_standin.map)
set_target_properties(comedi_standin PROPERTIES
  OUTPUT_NAME comedi
  SOVERSION 0
  LIBRARY_OUTPUT_DIRECTORY ${ATS_STANDIN_DIR}
  LINK_DEPENDS ${ATS_STANDIN_VERSION_SCRIPT}
)
# Compiled against the system comedilib.h (the same header the product uses), without
# _COMEDILIB_STRICT_ABI; never linked against libcomedi itself.
target_include_directories(comedi_standin PRIVATE ${COMEDILIB_INCLUDE_DIRS})
# The simulated rig is linked in statically; --exclude-libs keeps its symbols (and those of
# ats_daq and ats_model) out of the dynamic symbol table, the version script hides the rest.
target_link_libraries(comedi_standin PRIVATE ats_hw_sim Threads::Threads ats_warnings)
target_link_options(comedi_standin PRIVATE
  -Wl,--version-script=${ATS_STANDIN_VERSION_SCRIPT}
  -Wl,--exclude-libs,ALL
  -Wl,-z,defs
)
