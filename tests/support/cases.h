#pragma once

#include <string>
#include <vector>

#include "model/case_file.h"

namespace ats::test {

/// Path of a file shipped under config/.
inline std::string configPath(const std::string& name) {
  return std::string(ATS_CONFIG_DIR) + "/" + name;
}

/// A shipped case, optionally with `--set` overrides.
inline model::Case shippedCase(const std::string& name,
                               const std::vector<std::string>& overrides = {}) {
  return model::loadCase(configPath(name), overrides);
}

}  // namespace ats::test
