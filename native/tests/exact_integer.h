// Exact reference arithmetic for tests: a minimal arbitrary-precision integer and
// the exact conversion of doubles to integers on a common power-of-two scale. Shared
// by the predicate and distance tests, which use it as an independent oracle.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace vitrify::testing {

__extension__ typedef unsigned __int128 U128;  // __extension__: quiet under -Wpedantic

// Minimal signed arbitrary-precision integer (sign-magnitude, 32-bit limbs): only
// what an exact determinant of scaled doubles needs.
struct BigInt {
  int sgn = 0;                     // -1, 0, +1
  std::vector<std::uint32_t> mag;  // little-endian, no leading zero limbs

  static int cmp_mag(const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
    if (a.size() != b.size()) return a.size() < b.size() ? -1 : 1;
    for (std::size_t i = a.size(); i-- > 0;)
      if (a[i] != b[i]) return a[i] < b[i] ? -1 : 1;
    return 0;
  }
  static void trim(std::vector<std::uint32_t>& a) {
    while (!a.empty() && a.back() == 0) a.pop_back();
  }
  static std::vector<std::uint32_t> add_mag(const std::vector<std::uint32_t>& a,
                                            const std::vector<std::uint32_t>& b) {
    std::vector<std::uint32_t> r(std::max(a.size(), b.size()) + 1, 0);
    std::uint64_t carry = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const std::uint64_t s = carry + (i < a.size() ? a[i] : 0) + (i < b.size() ? b[i] : 0);
      r[i] = static_cast<std::uint32_t>(s);
      carry = s >> 32;
    }
    trim(r);
    return r;
  }
  static std::vector<std::uint32_t> sub_mag(const std::vector<std::uint32_t>& a,
                                            const std::vector<std::uint32_t>& b) {  // a >= b
    std::vector<std::uint32_t> r(a.size(), 0);
    std::int64_t borrow = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      std::int64_t d = std::int64_t{a[i]} - (i < b.size() ? std::int64_t{b[i]} : 0) - borrow;
      borrow = d < 0;
      if (d < 0) d += std::int64_t{1} << 32;
      r[i] = static_cast<std::uint32_t>(d);
    }
    trim(r);
    return r;
  }

  // m * 2^shift for an integer m and shift >= 0.
  static BigInt from_scaled(std::int64_t m, int shift) {
    BigInt r;
    if (m == 0) return r;
    r.sgn = m < 0 ? -1 : 1;
    std::uint64_t u = m < 0 ? std::uint64_t(0) - static_cast<std::uint64_t>(m) : static_cast<std::uint64_t>(m);
    r.mag.assign(static_cast<std::size_t>(shift / 32), 0);
    const int bits = shift % 32;
    const U128 w = static_cast<U128>(u) << bits;
    for (int k = 0; k < 3; ++k) r.mag.push_back(static_cast<std::uint32_t>(w >> (32 * k)));
    trim(r.mag);
    return r;
  }

  BigInt operator-() const {
    BigInt r = *this;
    r.sgn = -r.sgn;
    return r;
  }
  friend BigInt operator+(const BigInt& a, const BigInt& b) {
    if (a.sgn == 0) return b;
    if (b.sgn == 0) return a;
    BigInt r;
    if (a.sgn == b.sgn) {
      r.sgn = a.sgn;
      r.mag = add_mag(a.mag, b.mag);
      return r;
    }
    const int c = cmp_mag(a.mag, b.mag);
    if (c == 0) return r;
    r.sgn = c > 0 ? a.sgn : b.sgn;
    r.mag = c > 0 ? sub_mag(a.mag, b.mag) : sub_mag(b.mag, a.mag);
    return r;
  }
  friend BigInt operator-(const BigInt& a, const BigInt& b) { return a + (-b); }
  friend BigInt operator*(const BigInt& a, const BigInt& b) {
    BigInt r;
    if (a.sgn == 0 || b.sgn == 0) return r;
    r.sgn = a.sgn * b.sgn;
    std::vector<std::uint64_t> acc(a.mag.size() + b.mag.size() + 1, 0);
    for (std::size_t i = 0; i < a.mag.size(); ++i) {
      std::uint64_t carry = 0;
      for (std::size_t j = 0; j < b.mag.size(); ++j) {
        const std::uint64_t t = acc[i + j] + std::uint64_t{a.mag[i]} * b.mag[j] + carry;
        acc[i + j] = t & 0xffffffffu;
        carry = t >> 32;
      }
      for (std::size_t k = i + b.mag.size(); carry != 0; ++k) {
        const std::uint64_t t = acc[k] + carry;
        acc[k] = t & 0xffffffffu;
        carry = t >> 32;
      }
    }
    r.mag.assign(acc.begin(), acc.end());
    trim(r.mag);
    return r;
  }
};

// The doubles of one predicate call as exact integers: every value is m * 2^e with
// |m| < 2^53; all are scaled by the same power of two 2^-emin (which preserves the
// sign of a homogeneous determinant) so that they become integers.
inline std::vector<BigInt> to_common_integers(const std::vector<double>& xs) {
  int emin = 1 << 20;
  for (double x : xs)
    if (x != 0.0) {
      int e;
      std::frexp(x, &e);
      emin = std::min(emin, e - 53);
    }
  std::vector<BigInt> out;
  for (double x : xs) {
    if (x == 0.0) {
      out.emplace_back();
      continue;
    }
    int e;
    const double f = std::frexp(x, &e);
    const auto m = static_cast<std::int64_t>(std::ldexp(f, 53));
    out.push_back(BigInt::from_scaled(m, e - 53 - emin));
  }
  return out;
}

}  // namespace vitrify::testing
