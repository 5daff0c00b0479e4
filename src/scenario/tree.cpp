// The shape check of a YAML tree before anything reads it (reader.hpp tree_error).
//
// yaml-cpp resolves an alias to the anchored node itself, so `a: &x [*x]` is a node that
// contains itself and `[*x, *x, ...]` nested a few times (a "billion laughs") is a small
// graph that expands to an enormous tree. Every recursive walk of a scenario (the message
// printer, the section readers, the override's conversion to JSON) would follow it without
// end; this walk visits the tree once, as those walks would, with a bound on its depth and
// on the nodes it expands, and names the first key that breaks either.
#include <yaml-cpp/eventhandler.h>

#include <sstream>
#include <vector>

#include "scenario/reader.hpp"

namespace vff::scenario {
namespace {

struct Walk {
  std::vector<YAML::Node> ancestors;  ///< the nodes from the top-level value to the current one
  std::size_t nodes = 0;
  TreeError error;

  bool visit(const YAML::Node& n, const std::string& path, const std::string& top_key) {
    for (const YAML::Node& a : ancestors)
      if (a.is(n)) {
        error = {path, "an alias refers to a node that contains it (a cyclic alias)"};
        return false;
      }
    if (++nodes > kMaxTreeNodes) {
      error = {top_key, "expands to more than " + std::to_string(kMaxTreeNodes) +
                            " YAML nodes (an alias counts at every use), the limit of a scenario"};
      return false;
    }
    if (ancestors.size() >= kMaxTreeDepth) {
      error = {top_key, "nested deeper than " + std::to_string(kMaxTreeDepth) + " levels"};
      return false;
    }
    if (!n.IsSequence() && !n.IsMap()) return true;
    ancestors.push_back(n);
    bool ok = true;
    if (n.IsSequence()) {
      for (std::size_t i = 0; ok && i < n.size(); ++i) ok = visit(n[i], idx(path, i), top_key);
    } else {
      for (auto it = n.begin(); ok && it != n.end(); ++it) {
        const std::string p = it->first.IsScalar() ? sub(path, it->first.Scalar()) : sub(path, "(key)");
        ok = visit(it->first, p, top_key) && visit(it->second, p, top_key);
      }
    }
    ancestors.pop_back();
    return ok;
  }
};

/// Counts the parser's events and stops it (by throwing) at one more than the limit.
class EventCounter final : public YAML::EventHandler {
 public:
  struct Overflow {
    YAML::Mark mark;
  };
  void OnDocumentStart(const YAML::Mark& m) override { count(m); }
  void OnDocumentEnd() override { count(last_); }
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { count(m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { count(m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t, const std::string&) override { count(m); }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    count(m);
  }
  void OnSequenceEnd() override { count(last_); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    count(m);
  }
  void OnMapEnd() override { count(last_); }

 private:
  void count(const YAML::Mark& m) {
    last_ = m;
    if (++events_ > kMaxParseEvents) throw Overflow{m};
  }
  std::size_t events_ = 0;
  YAML::Mark last_ = YAML::Mark::null_mark();
};

}  // namespace

std::optional<YAML::Mark> parse_event_overflow(const std::string& yaml) {
  std::istringstream in(yaml);
  YAML::Parser parser(in);
  EventCounter counter;
  try {
    while (parser.HandleNextDocument(counter)) {
    }
  } catch (const EventCounter::Overflow& o) {
    return o.mark;
  }
  return std::nullopt;
}

TreeError tree_error(const YAML::Node& root, const std::string& path) {
  Walk w;
  const std::string top = path.empty() ? "(document)" : path;
  if (path.empty() && root.IsMap()) {
    // Name the top-level key whose value is too large, not the node where the count ran out.
    w.ancestors.push_back(root);
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string p = it->first.IsScalar() ? it->first.Scalar() : "(key)";
      if (!w.visit(it->first, p, p) || !w.visit(it->second, p, p)) return w.error;
    }
    return {};
  }
  w.visit(root, top, top);
  return w.error;
}

}  // namespace vff::scenario
