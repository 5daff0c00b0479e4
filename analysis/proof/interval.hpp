// Rigorous interval arithmetic for vff's proofs (MODEL.md §9, the proven level c_lo): a closed
// real interval whose every operation rounds outward (MPFI on MPFR), so that the result holds
// every value the exact operation takes on its operands. The only elementary function the
// proofs need is the square root, which MPFI computes correctly rounded outward.
#pragma once

#include <mpfi.h>

#include <Eigen/Core>
#include <string>

namespace vff::proof {

class Interval {
 public:
  /// [0, 0]
  Interval();
  /// [x, x] (implicit: Eigen's expressions build constants from doubles)
  Interval(double x);  // NOLINT(google-explicit-constructor)
  /// [lo, hi]; lo > hi or a NaN gives an empty interval (is_empty()).
  Interval(double lo, double hi);
  Interval(const Interval& o);
  Interval(Interval&& o) noexcept;
  Interval& operator=(const Interval& o);
  Interval& operator=(Interval&& o) noexcept;
  ~Interval();

  /// The bounds as doubles, rounded outward (down, up).
  double lower() const;
  double upper() const;
  /// A double inside the interval (its midpoint, rounded to nearest) and hi − lo (rounded up).
  double mid() const;
  double width() const;
  bool contains(double x) const;
  bool contains(const Interval& o) const;
  bool strictly_positive() const;
  bool strictly_negative() const;
  bool has_zero() const;
  bool is_empty() const;
  /// "[lo, hi]" with 17 significant digits.
  std::string str() const;

  Interval& operator+=(const Interval& o);
  Interval& operator-=(const Interval& o);
  Interval& operator*=(const Interval& o);
  Interval& operator/=(const Interval& o);
  friend Interval operator+(Interval a, const Interval& b) { return a += b; }
  friend Interval operator-(Interval a, const Interval& b) { return a -= b; }
  friend Interval operator*(Interval a, const Interval& b) { return a *= b; }
  friend Interval operator/(Interval a, const Interval& b) { return a /= b; }
  friend Interval operator-(const Interval& a);
  /// x² (tighter than x·x when x holds 0: [0, max²]) and √x (x ∩ [0, ∞); empty if x < 0).
  friend Interval sqr(const Interval& a);
  friend Interval sqrt(const Interval& a);
  /// The same bounds (Eigen's product kernels compare scalars with 0 and 1).
  friend bool operator==(const Interval& a, const Interval& b);
  friend bool operator!=(const Interval& a, const Interval& b) { return !(a == b); }
  /// The smallest interval holding both; their intersection (possibly empty).
  friend Interval hull(const Interval& a, const Interval& b);
  friend Interval intersect(const Interval& a, const Interval& b);

  /// The working precision of intervals made from now on in this thread [bits] (53 by
  /// default; a reference evaluation in a test uses more), at most kMaxPrecision.
  /// \throws std::invalid_argument beyond it or below 53.
  static void set_precision(long bits);
  static long precision();
  /// Test only: multiplication rounds its endpoints to nearest instead of outward (the bug the
  /// enclosure tests must catch). Off by default; per thread.
  static void inject_nearest_product(bool on);

  const __mpfi_struct* raw() const { return v_; }

  /// The largest precision an interval holds (its endpoints' limbs are stored inline).
  static constexpr long kMaxPrecision = 256;

 private:
  static constexpr int kMaxLimbs = 4;  // ⌈256 / 64⌉
  void init(long prec);
  mpfi_t v_;
  // The endpoints' significands live in the object, not on the heap (MPFR's custom interface):
  // an interval is made and destroyed without an allocation. MPFI never changes the precision
  // of its operands, so the storage never has to grow.
  mp_limb_t limbs_[2 * kMaxLimbs];
};

}  // namespace vff::proof

namespace Eigen {
/// Interval as an Eigen scalar: enough for matrix sums and products (no decompositions).
template <> struct NumTraits<vff::proof::Interval> : GenericNumTraits<double> {
  using Real = vff::proof::Interval;
  using NonInteger = vff::proof::Interval;
  using Literal = vff::proof::Interval;
  using Nested = vff::proof::Interval;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = 1, AddCost = 20, MulCost = 40 };
};
}  // namespace Eigen
