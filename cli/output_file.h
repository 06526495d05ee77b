#pragma once

#include <fstream>
#include <string>

namespace ats::cli {

/// Opens `path` for writing a CSV or report, with full double precision; throws ats::Error that
/// says what to do when it cannot.
std::ofstream openOutputFile(const std::string& path);

/// Flushes and checks the stream: a full disk surfaces here, not as a silently short file.
void finishOutputFile(std::ofstream& out, const std::string& path);

}  // namespace ats::cli
