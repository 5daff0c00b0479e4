// The gains of (33) and α of (19) as one flat vector k = (K_s (n), k_F, α, K_c (6), K_e (6)):
// the decision vector of the gain tuning and the parameters of the gain sensitivities
// (MODEL.md §10), and the gain axes of the region sweeps (§9). The layout, the names of the
// groups (as the scenario's `controller:` section and `tuning.free` write them) and the names
// of single entries are defined here once.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "control/controller.hpp"

namespace vff {

/// A group of gains, in the order of the flat layout.
enum class GainGroup { K_s, k_F, alpha, K_c, K_e };
inline constexpr std::array<GainGroup, 5> kGainGroups = {GainGroup::K_s, GainGroup::k_F, GainGroup::alpha,
                                                         GainGroup::K_c, GainGroup::K_e};

/// The group's key in the scenario's `controller:` section and in `tuning.free`.
inline const char* gain_group_name(GainGroup g) {
  switch (g) {
    case GainGroup::K_s: return "K_s";
    case GainGroup::k_F: return "k_F";
    case GainGroup::alpha: return "alpha";
    case GainGroup::K_c: return "K_c";
    case GainGroup::K_e: return "K_e";
  }
  return "?";
}

/// The group named `name` (gain_group_name's inverse), or nothing.
inline std::optional<GainGroup> gain_group_from_name(std::string_view name) {
  for (GainGroup g : kGainGroups)
    if (name == gain_group_name(g)) return g;
  return std::nullopt;
}

/// Offsets and names of the flat gain vector of an n-joint arm.
struct GainLayout {
  int n = 0;  ///< joints (the length of K_s)

  explicit GainLayout(int joints) : n(joints) {}
  /// Length of k: n + 14.
  int size() const { return n + 14; }
  /// k_F and α are scalars; K_s, K_c and K_e are diagonals, written as lists.
  static bool is_scalar(GainGroup g) { return g == GainGroup::k_F || g == GainGroup::alpha; }
  /// Number of entries of group g: n for K_s, 1 for k_F and α, 6 for K_c and K_e.
  int count(GainGroup g) const {
    return g == GainGroup::K_s ? n : (g == GainGroup::K_c || g == GainGroup::K_e) ? 6 : 1;
  }
  /// Index of the first entry of group g in k.
  int offset(GainGroup g) const {
    switch (g) {
      case GainGroup::K_s: return 0;
      case GainGroup::k_F: return n;
      case GainGroup::alpha: return n + 1;
      case GainGroup::K_c: return n + 2;
      case GainGroup::K_e: return n + 8;
    }
    return -1;
  }
  /// The group that holds entry i (0 ≤ i < size()).
  GainGroup group_of(int i) const {
    GainGroup last = GainGroup::K_s;
    for (GainGroup g : kGainGroups)
      if (i >= offset(g)) last = g;
    return last;
  }
  /// Name of entry i: "K_s[0]", "k_F", "alpha", "K_c[3]", "K_e[5]" (0-based indices).
  std::string name(int i) const {
    const GainGroup g = group_of(i);
    const std::string base = gain_group_name(g);
    return is_scalar(g) ? base : base + "[" + std::to_string(i - offset(g)) + "]";
  }
  /// The first entry of group g in G (count(g) entries follow contiguously).
  template <class S> static S* data(GainsT<S>& G, GainGroup g) {
    switch (g) {
      case GainGroup::K_s: return G.K_s.data();
      case GainGroup::k_F: return &G.k_F;
      case GainGroup::alpha: return &G.alpha;
      case GainGroup::K_c: return G.K_c.data();
      case GainGroup::K_e: return G.K_e.data();
    }
    return nullptr;
  }
  template <class S> static const S* data(const GainsT<S>& G, GainGroup g) {
    return data(const_cast<GainsT<S>&>(G), g);
  }
  /// k from the gains G (G.K_s of length n).
  template <class S> std::vector<S> pack(const GainsT<S>& G) const {
    std::vector<S> v(static_cast<size_t>(size()));
    for (GainGroup g : kGainGroups) {
      const S* p = data(G, g);
      for (int j = 0; j < count(g); ++j) v[static_cast<size_t>(offset(g) + j)] = p[j];
    }
    return v;
  }
  /// The gains from k (size() entries).
  template <class S> GainsT<S> unpack(const std::vector<S>& v) const {
    GainsT<S> G;
    G.K_s.resize(n);
    for (GainGroup g : kGainGroups) {
      S* p = data(G, g);
      for (int j = 0; j < count(g); ++j) p[j] = v[static_cast<size_t>(offset(g) + j)];
    }
    return G;
  }
};

}  // namespace vff
