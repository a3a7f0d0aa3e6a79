#pragma once
// Shared command-line handling for the sylva-* tools (not part of the library):
// flags, --help, --threads, --quiet, --json, and the error/exit-code contract
// (0 success, 1 data or processing error, 2 bad usage).

#include "sylva/core/error.hpp"
#include "sylva/core/exec.hpp"
#include "sylva/core/progress.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace sylva::cli {

/// Thrown for bad usage (exit code 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Parses `--name value`, `--name=value` and boolean `--flag`; the rest are positionals.
class Args {
public:
  /// @param flags names of boolean options (without "--"); every other option takes a value.
  Args(int argc, char** argv, std::vector<std::string> flags) : flags_(std::move(flags)) {
    flags_.push_back("help");
    flags_.push_back("quiet");
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "-h") a = "--help";
      if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
        std::string name = a.substr(2), value;
        const auto eq = name.find('=');
        const bool is_flag = std::find(flags_.begin(), flags_.end(), name.substr(0, eq)) != flags_.end();
        if (eq != std::string::npos) {
          value = name.substr(eq + 1);
          name = name.substr(0, eq);
        } else if (!is_flag) {
          if (i + 1 >= argc) throw UsageError("option --" + name + " needs a value");
          value = argv[++i];
        } else {
          value = "1";
        }
        options_[name].push_back(value);
      } else {
        positional_.push_back(a);
      }
    }
  }
  bool has(const std::string& name) const { return options_.count(name) > 0; }
  std::string get(const std::string& name, const std::string& fallback = "") const {
    auto it = options_.find(name);
    return it == options_.end() ? fallback : it->second.back();
  }
  std::vector<std::string> all(const std::string& name) const {
    auto it = options_.find(name);
    return it == options_.end() ? std::vector<std::string>{} : it->second;
  }
  double number(const std::string& name, double fallback) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (end == v.c_str() || *end != '\0') throw UsageError("option --" + name + ": '" + v + "' is not a number");
    return d;
  }
  long integer(const std::string& name, long fallback) const {
    if (!has(name)) return fallback;
    const std::string v = get(name);
    char* end = nullptr;
    const long d = std::strtol(v.c_str(), &end, 10);
    if (end == v.c_str() || *end != '\0') throw UsageError("option --" + name + ": '" + v + "' is not an integer");
    return d;
  }
  const std::vector<std::string>& positional() const { return positional_; }
  bool quiet() const { return has("quiet"); }
  bool help() const { return has("help"); }
  /// The execution policy from --threads N (default: all hardware threads).
  exec::par policy() const {
    const long t = integer("threads", 0);
    if (t < 0) throw UsageError("--threads must be >= 0");
    return exec::par(static_cast<unsigned>(t));
  }
  /// Rejects options not in `known` (plus the common ones).
  void allow(std::vector<std::string> known) const {
    known.insert(known.end(), {"help", "quiet", "threads", "json"});
    for (const auto& [name, v] : options_)
      if (std::find(known.begin(), known.end(), name) == known.end()) throw UsageError("unknown option --" + name);
  }

private:
  std::vector<std::string> flags_;
  std::map<std::string, std::vector<std::string>> options_;
  std::vector<std::string> positional_;
};

/// Runs a tool body with the exit-code contract: prints `<tool>: error: <msg>`.
inline int run(const char* tool, const char* usage, const std::function<int()>& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: error: %s\n%s", tool, e.what(), usage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool, e.what());
    return 1;
  }
}

}  // namespace sylva::cli
