#include "proof/interval.hpp"

#include <mpfr.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace vff::proof {
namespace {

thread_local long tl_precision = 53;
thread_local bool tl_nearest_product = false;

double to_double(mpfr_srcptr x, mpfr_rnd_t rnd) { return mpfr_get_d(x, rnd); }

/// A number MPFI computes into an MPFR variable (midpoint, diameter), as a double rounded rnd.
double through_mpfr(mpfi_srcptr v, int (*f)(mpfr_ptr, mpfi_srcptr), mpfr_rnd_t rnd) {
  mp_limb_t limbs[4];  // Interval::kMaxPrecision bits
  mpfr_t m;
  mpfr_custom_init(limbs, mpfi_get_prec(v));
  mpfr_custom_init_set(m, MPFR_ZERO_KIND, 0, mpfi_get_prec(v), limbs);
  f(m, v);
  return mpfr_get_d(m, rnd);
}

/// The injected bug: the four endpoint products rounded to nearest, their min and max.
void nearest_product(mpfi_ptr out, mpfi_srcptr a, mpfi_srcptr b) {
  mpfr_t p[4];
  for (auto& x : p) mpfr_init2(x, mpfi_get_prec(out));
  mpfr_mul(p[0], &a->left, &b->left, MPFR_RNDN);
  mpfr_mul(p[1], &a->left, &b->right, MPFR_RNDN);
  mpfr_mul(p[2], &a->right, &b->left, MPFR_RNDN);
  mpfr_mul(p[3], &a->right, &b->right, MPFR_RNDN);
  mpfr_srcptr lo = p[0], hi = p[0];
  for (const auto& x : p) {
    if (mpfr_less_p(x, lo)) lo = x;
    if (mpfr_greater_p(x, hi)) hi = x;
  }
  mpfi_interv_fr(out, lo, hi);
  for (auto& x : p) mpfr_clear(x);
}

}  // namespace

void Interval::init(long prec) {
  mpfr_custom_init(limbs_, prec);
  mpfr_custom_init_set(&v_->left, MPFR_ZERO_KIND, 0, prec, limbs_);
  mpfr_custom_init(limbs_ + kMaxLimbs, prec);
  mpfr_custom_init_set(&v_->right, MPFR_ZERO_KIND, 0, prec, limbs_ + kMaxLimbs);
}

Interval::Interval() { init(tl_precision); }

Interval::Interval(double x) {
  init(tl_precision);
  mpfi_set_d(v_, x);  // exact: the precision is at least a double's
}

Interval::Interval(double lo, double hi) {
  init(tl_precision);
  if (std::isnan(lo) || std::isnan(hi) || lo > hi) {
    mpfr_set_d(&v_->left, 1.0, MPFR_RNDN);  // an empty interval: left > right
    mpfr_set_d(&v_->right, 0.0, MPFR_RNDN);
  } else {
    mpfi_interv_d(v_, lo, hi);
  }
}

// Copies and moves copy the endpoints into the new object's own storage (a swap of the MPFR
// structs would leave them pointing into another object).
Interval::Interval(const Interval& o) {
  init(mpfi_get_prec(o.v_));
  mpfi_set(v_, o.v_);
}

Interval::Interval(Interval&& o) noexcept : Interval(static_cast<const Interval&>(o)) {}

Interval& Interval::operator=(const Interval& o) {
  if (this != &o) {
    if (mpfi_get_prec(v_) != mpfi_get_prec(o.v_)) init(mpfi_get_prec(o.v_));
    mpfi_set(v_, o.v_);
  }
  return *this;
}

Interval& Interval::operator=(Interval&& o) noexcept { return *this = static_cast<const Interval&>(o); }

Interval::~Interval() = default;  // nothing on the heap

double Interval::lower() const { return to_double(&v_->left, MPFR_RNDD); }
double Interval::upper() const { return to_double(&v_->right, MPFR_RNDU); }

double Interval::mid() const { return through_mpfr(v_, mpfi_mid, MPFR_RNDN); }
double Interval::width() const { return through_mpfr(v_, mpfi_diam_abs, MPFR_RNDU); }

bool Interval::contains(double x) const { return mpfi_is_inside_d(x, v_) > 0; }
bool Interval::contains(const Interval& o) const { return mpfi_is_inside(o.v_, v_) > 0; }
bool Interval::strictly_positive() const { return !is_empty() && mpfr_sgn(&v_->left) > 0; }
bool Interval::strictly_negative() const { return !is_empty() && mpfr_sgn(&v_->right) < 0; }
bool Interval::has_zero() const { return mpfi_has_zero(v_) > 0; }
bool Interval::is_empty() const { return mpfi_is_empty(v_) > 0 || mpfr_nan_p(&v_->left) || mpfr_nan_p(&v_->right); }

std::string Interval::str() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.17g, %.17g]", lower(), upper());
  return buf;
}

Interval& Interval::operator+=(const Interval& o) {
  mpfi_add(v_, v_, o.v_);
  return *this;
}
Interval& Interval::operator-=(const Interval& o) {
  mpfi_sub(v_, v_, o.v_);
  return *this;
}
Interval& Interval::operator*=(const Interval& o) {
  if (tl_nearest_product) {
    Interval r;
    nearest_product(r.v_, v_, o.v_);
    mpfi_set(v_, r.v_);
  } else {
    mpfi_mul(v_, v_, o.v_);
  }
  return *this;
}
Interval& Interval::operator/=(const Interval& o) {
  mpfi_div(v_, v_, o.v_);  // a divisor holding 0 gives (−∞, +∞) or NaN bounds: never strictly signed
  return *this;
}

Interval operator-(const Interval& a) {
  Interval r;
  mpfi_neg(r.v_, a.v_);
  return r;
}

Interval sqr(const Interval& a) {
  Interval r;
  mpfi_sqr(r.v_, a.v_);
  return r;
}

Interval sqrt(const Interval& a) {
  Interval r;
  mpfi_sqrt(r.v_, a.v_);  // MPFI: the square root of a ∩ [0, +∞)
  return r;
}

bool operator==(const Interval& a, const Interval& b) {
  return mpfr_equal_p(&a.v_->left, &b.v_->left) && mpfr_equal_p(&a.v_->right, &b.v_->right);
}

Interval hull(const Interval& a, const Interval& b) {
  Interval r;
  mpfi_union(r.v_, a.v_, b.v_);
  return r;
}

Interval intersect(const Interval& a, const Interval& b) {
  Interval r;
  mpfi_intersect(r.v_, a.v_, b.v_);
  return r;
}

void Interval::set_precision(long bits) {
  if (bits < 53 || bits > kMaxPrecision)
    throw std::invalid_argument("proof: interval precision must be 53 to " + std::to_string(kMaxPrecision) + " bits, got " +
                                std::to_string(bits));
  tl_precision = bits;
}
long Interval::precision() { return tl_precision; }
void Interval::inject_nearest_product(bool on) { tl_nearest_product = on; }

}  // namespace vff::proof
