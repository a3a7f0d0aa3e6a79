#pragma once
/// @file error.hpp
/// @brief sylva::Error, the one exception type thrown for bad input, and SYLVA_ASSERT
///        for the library's own invariants.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace sylva {

/// @brief Thrown for bad input: the message names the input (file, record, element),
///        the place and what was expected, e.g.
///        `plot7.las: header declares 1200 points, file ends after 1180 (byte 41672)`.
class Error : public std::runtime_error {
public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

namespace detail {
inline void append_all(std::ostringstream&) {}
template <class T, class... Rest>
void append_all(std::ostringstream& os, const T& first, const Rest&... rest) {
  os << first;
  append_all(os, rest...);
}
}  // namespace detail

/// @brief Concatenates the arguments with operator<< into a message.
template <class... Args>
std::string cat(const Args&... args) {
  std::ostringstream os;
  os.precision(10);
  detail::append_all(os, args...);
  return os.str();
}

/// @brief Throws sylva::Error with the concatenated arguments as message.
template <class... Args>
[[noreturn]] void fail(const Args&... args) {
  throw Error(cat(args...));
}

}  // namespace sylva

/// Guards sylva's own invariants (never user input: that gets sylva::Error at the
/// public boundary). Active in every build type; a failure is a bug in sylva.
#define SYLVA_ASSERT(cond)                                                          \
  do {                                                                              \
    if (!(cond))                                                                    \
      ::sylva::fail("internal error (please report): ", #cond, " at ", __FILE__, ":", \
                    __LINE__);                                                      \
  } while (0)
