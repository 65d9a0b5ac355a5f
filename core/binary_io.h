// Raw binary writing and bounded reading of trivially copyable values, vectors of them
// and strings (native byte order, counts as uint64): the solution file and the results
// ranks send each other.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <istream>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace radray {

/// Appends to a std::string or writes to an ostream.
class BinaryWriter {
 public:
  explicit BinaryWriter(std::string& out) : mString(&out) {}
  explicit BinaryWriter(std::ostream& out) : mStream(&out) {}

  void bytes(const void* data, size_t size);
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof(T));
  }
  /// The count, then the elements.
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod(static_cast<uint64_t>(v.size()));
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
  /// The length, then the characters.
  void str(const std::string& s) {
    pod(static_cast<uint64_t>(s.size()));
    bytes(s.data(), s.size());
  }

 private:
  std::string* mString = nullptr;
  std::ostream* mStream = nullptr;
};

/// Reads what a BinaryWriter wrote, from bytes in memory or from an istream's current
/// position to its end, never past that end: a read past it, or a count larger than what
/// is left, throws radray::Error with the caller's message (which names the file:
/// "solution file 'a.sol' is truncated or corrupt"), as does corrupt().
class BinaryReader {
 public:
  BinaryReader(std::string_view bytes, std::string corruptMessage);
  BinaryReader(std::istream& in, std::string corruptMessage);

  /// Reads `size` bytes; false (with nothing consumed) when fewer are left.
  bool tryBytes(void* data, size_t size);
  void bytes(void* data, size_t size) {
    if (!tryBytes(data, size)) corrupt();
  }
  template <class T>
  void pod(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof(T));
  }
  template <class T>
  T pod() {
    T v;
    pod(v);
    return v;
  }
  template <class T>
  void vec(std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto n = pod<uint64_t>();
    if (n > remaining() / std::max<size_t>(sizeof(T), 1)) corrupt();
    v.resize(n);
    if (n) bytes(v.data(), n * sizeof(T));
  }
  void str(std::string& s) {
    const auto n = pod<uint64_t>();
    if (n > remaining()) corrupt();
    s.resize(n);
    bytes(s.data(), n);
  }
  std::string str() {
    std::string s;
    str(s);
    return s;
  }
  /// `count` values of T in place, after their count (bytes in memory only; no copy).
  /// The pointer lives as long as the bytes.
  template <class T>
  const T* view(size_t& count) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto n = pod<uint64_t>();
    if (n > remaining() / std::max<size_t>(sizeof(T), 1)) corrupt();
    count = n;
    return reinterpret_cast<const T*>(take(n * sizeof(T)));
  }
  /// Bytes not read yet.
  uint64_t remaining() const { return mSize - mAt; }
  [[noreturn]] void corrupt() const;

 private:
  const char* take(size_t size);
  std::string_view mBytes;
  std::istream* mStream = nullptr;
  uint64_t mSize = 0, mAt = 0;
  std::string mMessage;
};

}  // namespace radray
