// The backend conformance suite run on the real ComediBackend over the comedilib stand-in,
// once per board profile: an NI M-series card (32-bit samples, fire line on its own DIO
// subdevice) and an AT-A2150S with the fire line on a separate DIO card.
//
// On a lab machine with a card (or the kernel's comedi_test driver), run it against the card
// instead: ATS_CONFORMANCE_RIG=/path/to/your.rig.json ./comedi_tests
// --gtest_filter='NiM*' (without the stand-in on LD_LIBRARY_PATH); see daq/README.md.

#include <cstdlib>

#include "tests/comedi/standin_rig.h"
#include "tests/daq/backend_conformance.h"

namespace ats::daq::conformance {
namespace {

daq::RigFile rigFor(const char* shipped) {
  if (const char* own = std::getenv("ATS_CONFORMANCE_RIG"))
    return loadRigFile(own);
  return test::standinRig(shipped);
}

struct NiMSeriesOverStandin {
  static RigFile rig() { return rigFor("ni_m_series.rig.json"); }
  static std::unique_ptr<Backend> make(const RigFile& rig) { return test::comediBackendFor(rig); }
};

struct A2150SWithDioCardOverStandin {
  static RigFile rig() { return rigFor("a2150s_dio.rig.json"); }
  static std::unique_ptr<Backend> make(const RigFile& rig) { return test::comediBackendFor(rig); }
};

INSTANTIATE_TYPED_TEST_SUITE_P(NiM, BackendConformance, NiMSeriesOverStandin);
INSTANTIATE_TYPED_TEST_SUITE_P(A2150S, BackendConformance, A2150SWithDioCardOverStandin);

}  // namespace
}  // namespace ats::daq::conformance
