#pragma once
/// @file atomic_file.hpp
/// @brief Writers write to `<path>.tmp-<pid>` and rename on success, so that no
///        output file is ever left half-written.

#include "sylva/core/error.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <unistd.h>

namespace sylva::io::detail {

/// An output file stream that becomes `path` only on commit(); destroyed without
/// commit (an exception, a cancel) it removes its temporary file.
class AtomicOutputFile {
public:
  explicit AtomicOutputFile(std::string path)
      : path_(std::move(path)), tmp_(path_ + ".tmp-" + std::to_string(::getpid())) {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) fail(path_, ": cannot open for writing (", std::strerror(errno), ")");
  }
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;
  ~AtomicOutputFile() {
    if (!committed_) {
      out_.close();
      std::remove(tmp_.c_str());
    }
  }
  std::ofstream& stream() { return out_; }
  const std::string& path() const { return path_; }
  /// Flushes, closes and renames the temporary file onto the target path.
  void commit() {
    out_.flush();
    if (!out_) fail(path_, ": write failed (disk full?)");
    out_.close();
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      std::remove(tmp_.c_str());
      fail(path_, ": cannot rename temporary file into place (", why, ")");
    }
    committed_ = true;
  }

private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Writes `text` to `path` atomically.
inline void write_text_file(const std::string& path, const std::string& text) {
  AtomicOutputFile f(path);
  f.stream() << text;
  f.commit();
}

}  // namespace sylva::io::detail
