// The message of the error a call throws, for tests that assert on messages: ErrorOf(f) is what()
// of the ccgs::Error (or the exception type given) `f` throws, `none` when it throws nothing.
// Header-only: any test program may include it.
#pragma once

#include <string>
#include <utility>

#include "framework/core/check.h"

namespace ccgs::test {

template <typename E = Error, typename F>
std::string ErrorOf(F&& f, const std::string& none = "") {
  try {
    std::forward<F>(f)();
  } catch (const E& e) {
    return e.what();
  }
  return none;
}

}  // namespace ccgs::test
