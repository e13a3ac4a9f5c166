#include "fuzzy_slam/packed_range_codes.h"

#include <numeric>

namespace fuzzy_slam {

PackedRangeCodes::PackedRangeCodes(const std::vector<uint16_t>& codes)
    : count_(static_cast<uint32_t>(codes.size())) {
  unsigned divisor = 0;
  for (uint16_t c : codes) {
    if (c != kInvalid && c != kNoReturn) divisor = std::gcd(divisor, static_cast<unsigned>(c));
    if (divisor == 1) break;
  }
  divisor_ = static_cast<uint16_t>(divisor == 0 ? 1 : divisor);

  std::vector<uint8_t> out;
  out.reserve(codes.size());
  size_t at = 0;
  auto put = [&](unsigned s) {
    if ((at & 1) == 0) out.push_back(0);
    out.back() |= static_cast<uint8_t>(s << ((at & 1) * 4));
    ++at;
  };
  auto putWhole = [&](unsigned v) {
    put(kWhole);
    for (int i = 0; i < 4; ++i) put((v >> (4 * i)) & 0xf);
  };
  int prev = 0;
  for (uint16_t c : codes) {
    if (c == kNoReturn) {
      put(kNoReturnSymbol);
      continue;
    }
    if (c == kInvalid) {
      putWhole(0);
      continue;
    }
    const int v = c / divisor_, step = v - prev;
    prev = v;
    if (step >= -kMaxSmallStep && step <= kMaxSmallStep) {
      put(static_cast<unsigned>(step + kMaxSmallStep));
    } else if (step >= -128 && step <= 127) {
      put(kByteStep);
      const unsigned b = static_cast<uint8_t>(static_cast<int8_t>(step));
      put(b & 0xf), put(b >> 4);
    } else {
      putWhole(static_cast<unsigned>(v));
    }
  }
  symbols_.assign(out.begin(), out.end());  // no spare capacity
}

std::vector<uint16_t> PackedRangeCodes::codes() const {
  std::vector<uint16_t> out(count_);
  forEach([&](size_t k, uint16_t c) { out[k] = c; });
  return out;
}

}  // namespace fuzzy_slam
