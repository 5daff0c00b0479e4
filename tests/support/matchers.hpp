// Catch2 matchers and named tolerances shared by the test suites (STYLE.md, Tests).
//
// Every assertion on a floating-point value goes through one of these matchers with one of
// the named tolerances below, never a bare literal; each matcher prints the measured error
// next to the allowed one when it fails.
#pragma once

#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "lie/se3.hpp"

namespace vff::test {

// ---- named tolerances ---------------------------------------------------------------------

/// A few ulps: quantities computed without cancellation (φ near θ = 0 against 2 sin²(θ/2)).
inline constexpr double kUlps = 1e-15;
/// Round-off only: identities between O(1) quantities evaluated in double by different
/// formulas (group laws, closed forms, AD against hand-derived derivatives).
inline constexpr double kTight = 1e-12;
/// Round-off amplified by conditioning: ~1e3 (the paper's image-Jacobian cond) × kTight.
inline constexpr double kConditioned = 1e-9;
/// Central finite differences with the relative step of support/fd.hpp (error ≈ ε^(2/3)
/// times the third derivative; 1e-7 leaves two to three decades of margin).
inline constexpr double kFd = 1e-7;
/// "Detectably different": a discrepancy must exceed this multiple of kFd before a test may
/// claim that FD would have caught it.
inline constexpr double kDetectFactor = 1e3;
/// Bounds for the observed convergence ratio of a second-order (O(h²)) error under h → h/2.
inline constexpr double kSecondOrderRatioLo = 3.5;
inline constexpr double kSecondOrderRatioHi = 4.5;
/// Relative agreement to two significant digits (half a unit in the second digit of a
/// value whose leading digit is 1 is 5 %; of one whose leading digit is 9, 0.55 %): used
/// with round_sig() rather than as a plain relative bound where the spec says "2 digits".
inline constexpr int kTwoDigits = 2;

/// ‖a − b‖∞ / ‖b‖∞ of two equally long vectors, b the reference (e.g. central differences).
inline double rel_inf_error(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num = std::max(num, std::abs(a[i] - b[i]));
    den = std::max(den, std::abs(b[i]));
  }
  return num / den;
}

/// x rounded to `digits` significant digits.
inline double round_sig(double x, int digits) {
  if (x == 0.0) return 0.0;
  const double e = std::floor(std::log10(std::abs(x))) - (digits - 1);
  const double s = std::pow(10.0, e);
  return std::round(x / s) * s;
}

// ---- margin ledger -------------------------------------------------------------------------
// With VFF_TOLERANCE_REPORT set in the environment, every matcher records its worst
// measured/allowed ratio per (test case, tolerance) and the table is printed at exit: the
// way to see how much margin each named tolerance has (ratio 1 = at the limit).

class ToleranceLedger {
 public:
  static ToleranceLedger& instance() {
    static ToleranceLedger ledger;
    return ledger;
  }
  void record(double allowed_tol, double measured, double allowed) {
    if (!enabled_ || paused_ || !(allowed > 0)) return;
    const std::string key = Catch::getResultCapture().getCurrentTestName() + " | tol " + fmt_short(allowed_tol);
    Entry& e = entries_[key];
    const double ratio = measured / allowed;
    if (ratio >= e.ratio) e = {ratio, measured};
  }
  ~ToleranceLedger() {
    if (!enabled_) return;
    std::printf("worst measured/allowed per test and tolerance (measured error in brackets):\n");
    for (const auto& [key, e] : entries_) std::printf("  %9.2e [%9.2e]  %s\n", e.ratio, e.measured, key.c_str());
  }

 private:
  struct Entry {
    double ratio = -1, measured = 0;
  };
  ToleranceLedger() : enabled_(std::getenv("VFF_TOLERANCE_REPORT") != nullptr) {}
  static std::string fmt_short(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0e", x);
    return buf;
  }
  friend class LedgerPause;
  bool enabled_;
  bool paused_ = false;
  std::map<std::string, Entry> entries_;
};

/// Suspends the ledger for deliberate negative checks (see rejects()).
class LedgerPause {
 public:
  LedgerPause() { ToleranceLedger::instance().paused_ = true; }
  ~LedgerPause() { ToleranceLedger::instance().paused_ = false; }
  LedgerPause(const LedgerPause&) = delete;
  LedgerPause& operator=(const LedgerPause&) = delete;
};

/// True if `matcher` rejects `value`: the negative checks that show a test can fail
/// (`REQUIRE(rejects(IsNear(x, kTight), x_wrong))`), kept out of the margin ledger.
template <class Matcher, class T> bool rejects(const Matcher& matcher, const T& value) {
  const LedgerPause pause;
  return !matcher.match(value);
}

// ---- helpers ------------------------------------------------------------------------------

inline std::string fmt(double x) {
  std::ostringstream os;
  os.precision(3);
  os << std::scientific << x;
  return os.str();
}

inline std::string fmt(const Eigen::MatrixXd& m) {
  std::ostringstream os;
  os.precision(10);
  os << m;
  return os.str();
}

/// Quaternion distance that accepts q ≡ −q: min(|a − b|, |a + b|).
inline double quat_distance(const Vec4<double>& a, const Vec4<double>& b) {
  return std::min((a - b).norm(), (a + b).norm());
}

// ---- matrices -----------------------------------------------------------------------------

/// |a − e|_max ≤ tol · max(floor, |e|_max): relative to the expected matrix's scale, with an
/// absolute floor (default 1, i.e. mixed absolute/relative).
class IsNearMatcher : public Catch::MatcherBase<Eigen::MatrixXd> {
 public:
  IsNearMatcher(Eigen::MatrixXd expected, double tol, double floor)
      : expected_(std::move(expected)), tol_(tol), floor_(floor) {}
  bool match(const Eigen::MatrixXd& a) const override {
    if (a.rows() != expected_.rows() || a.cols() != expected_.cols()) {
      err_ = -1;
      return false;
    }
    const double scale = std::max(floor_, expected_.size() ? expected_.cwiseAbs().maxCoeff() : 0.0);
    err_ = expected_.size() ? (a - expected_).cwiseAbs().maxCoeff() : 0.0;
    allowed_ = tol_ * scale;
    ToleranceLedger::instance().record(tol_, err_, allowed_);
    return err_ <= allowed_ && std::isfinite(err_);
  }
  std::string describe() const override {
    if (err_ < 0) return "has the shape " + std::to_string(expected_.rows()) + "x" + std::to_string(expected_.cols());
    return "is near (max |diff| = " + fmt(err_) + ", allowed " + fmt(allowed_) + ")\n" + fmt(expected_);
  }

 private:
  Eigen::MatrixXd expected_;
  double tol_, floor_;
  mutable double err_ = 0, allowed_ = 0;
};

/// Mixed tolerance: |a − e|_max ≤ tol · max(1, |e|_max).
inline IsNearMatcher IsNear(const Eigen::MatrixXd& expected, double tol) { return {expected, tol, 1.0}; }
/// Pure relative tolerance: |a − e|_max ≤ tol · |e|_max (for small-scale quantities).
inline IsNearMatcher IsNearRel(const Eigen::MatrixXd& expected, double tol) { return {expected, tol, 0.0}; }

/// Scalars: |a − e| ≤ tol · max(floor, |e|).
class IsCloseMatcher : public Catch::MatcherBase<double> {
 public:
  IsCloseMatcher(double expected, double tol, double floor) : expected_(expected), tol_(tol), floor_(floor) {}
  bool match(const double& a) const override {
    err_ = std::abs(a - expected_);
    allowed_ = tol_ * std::max(floor_, std::abs(expected_));
    ToleranceLedger::instance().record(tol_, err_, allowed_);
    return err_ <= allowed_ && std::isfinite(a);
  }
  std::string describe() const override {
    std::ostringstream os;
    os.precision(17);
    os << "is close to " << expected_ << " (|diff| = " << fmt(err_) << ", allowed " << fmt(allowed_) << ")";
    return os.str();
  }

 private:
  double expected_, tol_, floor_;
  mutable double err_ = 0, allowed_ = 0;
};

inline IsCloseMatcher IsClose(double expected, double tol) { return {expected, tol, 1.0}; }
inline IsCloseMatcher IsCloseRel(double expected, double tol) { return {expected, tol, 0.0}; }
/// |a| ≤ tol.
inline IsCloseMatcher IsSmall(double tol) { return {0.0, tol, 1.0}; }

/// (A + Aᵀ)/2 ≈ 0 relative to |A|_max (floor 1).
class IsSkewMatcher : public Catch::MatcherBase<Eigen::MatrixXd> {
 public:
  explicit IsSkewMatcher(double tol) : tol_(tol) {}
  bool match(const Eigen::MatrixXd& a) const override {
    err_ = (0.5 * (a + a.transpose())).cwiseAbs().maxCoeff();
    allowed_ = tol_ * std::max(1.0, a.cwiseAbs().maxCoeff());
    ToleranceLedger::instance().record(tol_, err_, allowed_);
    return err_ <= allowed_;
  }
  std::string describe() const override { return "is skew (max |sym part| = " + fmt(err_) + ", allowed " + fmt(allowed_) + ")"; }

 private:
  double tol_;
  mutable double err_ = 0, allowed_ = 0;
};
inline IsSkewMatcher IsSkew(double tol) { return IsSkewMatcher(tol); }

/// Symmetric (to tol relative) with all eigenvalues > 0.
class IsSpdMatcher : public Catch::MatcherBase<Eigen::MatrixXd> {
 public:
  explicit IsSpdMatcher(double tol) : tol_(tol) {}
  bool match(const Eigen::MatrixXd& a) const override {
    asym_ = (a - a.transpose()).cwiseAbs().maxCoeff();
    if (asym_ > tol_ * std::max(1.0, a.cwiseAbs().maxCoeff())) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (a + a.transpose()));
    lmin_ = es.eigenvalues().minCoeff();
    return lmin_ > 0;
  }
  std::string describe() const override {
    return "is symmetric positive definite (|A − Aᵀ|_max = " + fmt(asym_) + ", λ_min = " + fmt(lmin_) + ")";
  }

 private:
  double tol_;
  mutable double asym_ = 0, lmin_ = 0;
};
inline IsSpdMatcher IsSymmetricPositiveDefinite(double tol) { return IsSpdMatcher(tol); }

// ---- Lie groups ---------------------------------------------------------------------------

/// Rotation matrices compared through their unit quaternions, accepting q ≡ −q (so it is
/// well-defined at θ = π, where the sign chosen by quat_from_R is arbitrary).
class IsNearSO3Matcher : public Catch::MatcherBase<Mat3<double>> {
 public:
  IsNearSO3Matcher(const Mat3<double>& expected, double tol) : expected_(expected), tol_(tol) {}
  bool match(const Mat3<double>& R) const override {
    err_ = quat_distance(quat_from_R<double>(R), quat_from_R<double>(expected_));
    ToleranceLedger::instance().record(tol_, err_, tol_);
    return err_ <= tol_;
  }
  std::string describe() const override {
    return "is near the rotation (quaternion distance " + fmt(err_) + ", allowed " + fmt(tol_) + ")\n" +
           fmt(Eigen::MatrixXd(expected_));
  }

 private:
  Mat3<double> expected_;
  double tol_;
  mutable double err_ = 0;
};
inline IsNearSO3Matcher IsNearSO3(const Mat3<double>& expected, double tol) { return {expected, tol}; }

/// Poses: |Δp|_max ≤ tol · max(1, |p|_max) and quaternion distance ≤ tol (q ≡ −q accepted).
class IsNearSE3Matcher : public Catch::MatcherBase<Pose<double>> {
 public:
  IsNearSE3Matcher(const Pose<double>& expected, double tol) : expected_(expected), tol_(tol) {}
  bool match(const Pose<double>& g) const override {
    err_p_ = (g.p - expected_.p).cwiseAbs().maxCoeff();
    allowed_p_ = tol_ * std::max(1.0, expected_.p.cwiseAbs().maxCoeff());
    err_q_ = quat_distance(quat_from_R<double>(g.R), quat_from_R<double>(expected_.R));
    ToleranceLedger::instance().record(tol_, err_p_, allowed_p_);
    ToleranceLedger::instance().record(tol_, err_q_, tol_);
    return err_p_ <= allowed_p_ && err_q_ <= tol_;
  }
  std::string describe() const override {
    return "is near the pose (|Δp| = " + fmt(err_p_) + ", allowed " + fmt(allowed_p_) + "; quaternion distance " +
           fmt(err_q_) + ", allowed " + fmt(tol_) + ")\n" + fmt(Eigen::MatrixXd(expected_.matrix()));
  }

 private:
  Pose<double> expected_;
  double tol_;
  mutable double err_p_ = 0, allowed_p_ = 0, err_q_ = 0;
};
inline IsNearSE3Matcher IsNearSE3(const Pose<double>& expected, double tol) { return {expected, tol}; }

}  // namespace vff::test

namespace Catch {
template <> struct StringMaker<vff::Pose<double>> {
  static std::string convert(const vff::Pose<double>& g) {
    std::ostringstream os;
    os.precision(10);
    os << '\n' << g.matrix();
    return os.str();
  }
};
}  // namespace Catch
