#include "cli/output_file.h"

#include <iomanip>
#include <limits>

#include "model/error.h"

namespace ats::cli {

std::ofstream openOutputFile(const std::string& path) {
  std::ofstream out(path);
  if (!out) {
    throw Error("cannot write " + path, "check that the folder exists and is writable");
  }
  out << std::setprecision(std::numeric_limits<double>::max_digits10);
  return out;
}

void finishOutputFile(std::ofstream& out, const std::string& path) {
  if (!out.flush()) {
    throw Error("writing " + path + " failed", "check the free disk space");
  }
}

}  // namespace ats::cli
