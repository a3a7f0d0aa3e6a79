#pragma once
/// @file las_bytes.hpp
/// @brief Little-endian loads/stores and byte sources (file, memory) for the LAS
///        reader: every read is bounds-checked against the source size.

#include "sylva/core/error.hpp"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace sylva::io::detail {

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
inline constexpr bool host_is_big_endian = true;
#else
inline constexpr bool host_is_big_endian = false;
#endif

/// Reverses the bytes of a trivially copyable value (used on big-endian hosts only).
template <class T>
T byte_swapped(T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) {
    const unsigned char t = b[i];
    b[i] = b[sizeof(T) - 1 - i];
    b[sizeof(T) - 1 - i] = t;
  }
  std::memcpy(&v, b, sizeof(T));
  return v;
}

/// Loads a little-endian T from unaligned memory.
template <class T>
inline T load_le(const unsigned char* p) {
  static_assert(std::is_trivially_copyable_v<T>, "load_le needs a trivially copyable type");
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (host_is_big_endian && sizeof(T) > 1) v = byte_swapped(v);
  return v;
}

/// Stores T little-endian into unaligned memory.
template <class T>
inline void store_le(unsigned char* p, T v) {
  static_assert(std::is_trivially_copyable_v<T>, "store_le needs a trivially copyable type");
  if constexpr (host_is_big_endian && sizeof(T) > 1) v = byte_swapped(v);
  std::memcpy(p, &v, sizeof(T));
}

/// A fixed-width, NUL-padded character field as a string (stops at the first NUL).
inline std::string load_fixed_string(const unsigned char* p, std::size_t n) {
  std::size_t len = 0;
  while (len < n && p[len] != 0) ++len;
  return std::string(reinterpret_cast<const char*>(p), len);
}

/// Writes `s` into a fixed-width field, truncated to n bytes and NUL-padded.
inline void store_fixed_string(unsigned char* p, std::size_t n, const std::string& s) {
  std::memset(p, 0, n);
  std::memcpy(p, s.data(), s.size() < n ? s.size() : n);
}

/// Random-access bytes with a known size. Reads past the end throw sylva::Error.
class ByteSource {
public:
  explicit ByteSource(std::string name) : name_(std::move(name)) {}
  virtual ~ByteSource() = default;
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  /// File name used in every error message.
  const std::string& name() const { return name_; }
  std::uint64_t size() const { return size_; }
  /// Copies bytes [offset, offset + n) into dst; throws when they are not all there.
  void read_at(std::uint64_t offset, void* dst, std::size_t n) {
    if (offset > size_ || n > size_ - offset)
      fail(name_, ": unexpected end of file reading ", n, " bytes at byte ", offset, " (file has ", size_, " bytes)");
    read_raw(offset, dst, n);
  }

protected:
  virtual void read_raw(std::uint64_t offset, void* dst, std::size_t n) = 0;
  std::string name_;
  std::uint64_t size_ = 0;
};

/// A file read with pread(2): no stream state, any number of large reads.
class FileSource final : public ByteSource {
public:
  explicit FileSource(const std::string& path) : ByteSource(path) {
    fd_ = ::open(path.c_str(), O_RDONLY);
    if (fd_ < 0) fail(path, ": cannot open (", std::strerror(errno), ")");
    struct stat st {};
    if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd_);
      fd_ = -1;
      fail(path, ": not a regular file");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~FileSource() override {
    if (fd_ >= 0) ::close(fd_);
  }

protected:
  void read_raw(std::uint64_t offset, void* dst, std::size_t n) override {
    auto* out = static_cast<unsigned char*>(dst);
    while (n > 0) {
      const ssize_t got = ::pread(fd_, out, n, static_cast<off_t>(offset));
      if (got < 0) {
        if (errno == EINTR) continue;
        fail(name_, ": read error at byte ", offset, " (", std::strerror(errno), ")");
      }
      if (got == 0) fail(name_, ": file shrank while reading (byte ", offset, ")");
      out += got;
      offset += static_cast<std::uint64_t>(got);
      n -= static_cast<std::size_t>(got);
    }
  }

private:
  int fd_ = -1;
};

/// Bytes already in memory (the caller keeps them alive), e.g. for fuzzing.
class MemorySource final : public ByteSource {
public:
  MemorySource(const void* data, std::size_t size, std::string name)
      : ByteSource(std::move(name)), data_(static_cast<const unsigned char*>(data)) {
    size_ = size;
  }

protected:
  void read_raw(std::uint64_t offset, void* dst, std::size_t n) override {
    if (n > 0) std::memcpy(dst, data_ + offset, n);
  }

private:
  const unsigned char* data_;
};

}  // namespace sylva::io::detail
