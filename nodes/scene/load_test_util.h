// Test helper (header-only) for the loader tests: what a LoadError says. Not part of the library.
#pragma once
#include <functional>
#include <string>

#include "scene/load_common.h"

// The message contains `part` (printed whole when it does not).
#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << "message: " << (msg)

namespace iif::scene::testing {

// The message of the LoadError f throws, or "" when it throws none.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const LoadError& e) {
    return e.what();
  }
  return "";
}

}  // namespace iif::scene::testing
