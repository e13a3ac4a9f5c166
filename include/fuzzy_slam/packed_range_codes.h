// PackedRangeCodes: a kept scan's 16-bit range codes (CompactScan) packed
// without loss. Neighbouring beams mostly see nearby ranges, so each code is
// kept as the step from the previous hit's, in units of the scan's common
// divisor (10 for a log in centimetres), in 4-bit symbols:
//   0-12   the step -6..+6
//   13     a no-return (kNoReturn)
//   14     the step in the next two symbols (-128..+127)
//   15     the code over the divisor in the next four (0: invalid, kInvalid)
// Unpacking gives the same codes back, so a map drawn from them is the same.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fuzzy_slam {

class PackedRangeCodes {
 public:
  static constexpr uint16_t kInvalid = 0, kNoReturn = 0xffff;

  PackedRangeCodes() = default;
  explicit PackedRangeCodes(const std::vector<uint16_t>& codes);

  size_t size() const { return count_; }
  // f(k, code) for every code in order.
  template <class F>
  void forEach(F&& f) const;
  std::vector<uint16_t> codes() const;
  // Its heap: the symbols.
  size_t heapBytes() const { return symbols_.capacity(); }

 private:
  enum : uint8_t { kSmallSteps = 13, kNoReturnSymbol = 13, kByteStep = 14, kWhole = 15 };
  static constexpr int kMaxSmallStep = 6;

  std::vector<uint8_t> symbols_;  // two a byte, the first in the low half
  uint32_t count_ = 0;
  uint16_t divisor_ = 1;  // of every hit's code
};

template <class F>
void PackedRangeCodes::forEach(F&& f) const {
  size_t at = 0;  // symbol index
  auto next = [&]() -> unsigned {
    const unsigned s = (symbols_[at >> 1] >> ((at & 1) * 4)) & 0xf;
    ++at;
    return s;
  };
  unsigned prev = 0;  // the last hit's code over the divisor
  for (uint32_t k = 0; k < count_; ++k) {
    const unsigned s = next();
    if (s == kNoReturnSymbol) {
      f(k, kNoReturn);
      continue;
    }
    if (s < kSmallSteps) {
      prev = prev + s - kMaxSmallStep;
    } else if (s == kByteStep) {
      const unsigned lo = next();
      prev = prev + static_cast<int8_t>(lo | next() << 4);
    } else {
      unsigned v = 0;
      for (int i = 0; i < 4; ++i) v |= next() << (4 * i);
      if (v == 0) {
        f(k, kInvalid);
        continue;
      }
      prev = v;
    }
    f(k, static_cast<uint16_t>(prev * divisor_));
  }
}

}  // namespace fuzzy_slam
