add_library(ats_daq_comedi comedi_backend.cpp)
target_link_libraries(ats_daq_comedi PUBLIC ats_daq PRIVATE PkgConfig::COMEDILIB ats_warnings)
