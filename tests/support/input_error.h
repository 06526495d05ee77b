#pragma once

#include <functional>

#include <gtest/gtest.h>

#include "model/error.h"

namespace ats::test {

/// Runs `f` expecting it to throw an ats::InputError and returns it; records a test failure
/// (and returns an empty error) if `f` throws something else or nothing.
inline InputError inputErrorFrom(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ats::InputError, got another exception: " << e.what();
    return InputError("", "");
  }
  ADD_FAILURE() << "expected ats::InputError, nothing was thrown: the input was accepted";
  return InputError("", "");
}

}  // namespace ats::test
