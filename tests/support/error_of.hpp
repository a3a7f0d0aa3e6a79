#pragma once
// Test helper: the message of the sylva::Error a call throws.
#include "sylva/core/error.hpp"

#include <string>
#include <utility>

namespace sylva::test {

/// Runs f(); returns the message of the sylva::Error it throws, or "" when it throws
/// none (any other exception propagates, so doctest reports it).
template <class F>
std::string error_of(F&& f) {
  try {
    std::forward<F>(f)();
  } catch (const sylva::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace sylva::test
