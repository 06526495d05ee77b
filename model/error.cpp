#include "error.h"

#include <utility>

namespace ats {

Error::Error(const std::string& message, std::string hint)
    : std::runtime_error(message), hint_(std::move(hint)) {}

InputError::InputError(std::string field, const std::string& message, std::string hint)
    : Error(field + ": " + message, std::move(hint)), field_(std::move(field)), detail_(message) {}

}  // namespace ats
