// What the fuzz targets share: a property check that reports and aborts (libFuzzer then
// saves the input), and scalars read from the fuzzer's bytes bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace quatfeat::fuzz {

/// Aborts with `what` when the property `ok` fails.
inline void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "quatfeat fuzz: property violated: %s\n", what);
  std::abort();
}

/// Values of a trivially copyable type taken from the input bytes as they are (every bit
/// pattern: NaN, inf, subnormals); zero once the bytes run out.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  template <typename T>
  T next() {
    T v{};
    if (size_ >= sizeof(T)) {
      std::memcpy(&v, data_, sizeof(T));
      data_ += sizeof(T);
      size_ -= sizeof(T);
    } else {
      size_ = 0;
    }
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
};

}  // namespace quatfeat::fuzz
