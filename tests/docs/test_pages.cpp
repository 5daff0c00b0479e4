// The pages stand on their own: they name no path outside the repository and every relative
// link in them leads to a file of the repository (and to a heading there, if it names one).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <cctype>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::vector<fs::path> pages() {
  const fs::path root(VFF_SOURCE_DIR);
  std::vector<fs::path> v{root / "README.md"};
  for (const auto& e : fs::directory_iterator(root / "docs"))
    if (e.path().extension() == ".md") v.push_back(e.path());
  return v;
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> v;
  for (std::string l; std::getline(f, l);) v.push_back(l);
  return v;
}

/// The anchors GitHub gives the headings of a Markdown page (lower case; letters, digits, '-'
/// and '_' kept, spaces to '-', everything else, non-ASCII included, dropped).
std::set<std::string> anchors(const fs::path& p) {
  std::set<std::string> a;
  bool fenced = false;
  for (const std::string& l : lines_of(p)) {
    if (l.rfind("```", 0) == 0) fenced = !fenced;
    if (fenced || l.rfind("#", 0) != 0) continue;
    const size_t start = l.find_first_not_of('#');
    std::string slug;
    for (size_t i = start; i < l.size(); ++i) {
      const unsigned char c = static_cast<unsigned char>(l[i]);
      if (std::isalnum(c) && c < 128) slug.push_back(static_cast<char>(std::tolower(c)));
      else if (c == ' ' || c == '-' || c == '_') slug.push_back(c == ' ' ? '-' : static_cast<char>(c));
    }
    while (!slug.empty() && slug.front() == '-') slug.erase(slug.begin());
    a.insert(slug);
  }
  return a;
}

}  // namespace

TEST_CASE("README.md and docs/*.md name no path outside the repository", "[docs]") {
  const auto ps = pages();
  REQUIRE(ps.size() >= 6);  // README, MODEL, usage, tuning, findings, contributing
  for (const fs::path& p : ps) {
    const auto ls = lines_of(p);
    for (size_t i = 0; i < ls.size(); ++i)
      for (const char* bad : {"../shared", "/work", "/tmp", "/home/"}) {
        INFO(fs::relative(p, VFF_SOURCE_DIR).string() << ":" << i + 1 << ": " << ls[i]);
        CHECK(ls[i].find(bad) == std::string::npos);
      }
  }
}

TEST_CASE("every relative link in README.md and docs/*.md leads to a file (and heading) of the repository", "[docs]") {
  const fs::path root = fs::canonical(VFF_SOURCE_DIR);
  static const std::regex link(R"(\]\(([^)#\s]+)(#[^)]*)?\))");
  int links = 0;
  for (const fs::path& p : pages()) {
    const auto ls = lines_of(p);
    for (size_t i = 0; i < ls.size(); ++i)
      for (std::sregex_iterator it(ls[i].begin(), ls[i].end(), link), end; it != end; ++it) {
        const std::string target = (*it)[1];
        if (target.find("://") != std::string::npos || target.rfind("mailto:", 0) == 0) continue;
        ++links;
        const fs::path full = fs::weakly_canonical(p.parent_path() / target);
        INFO(fs::relative(p, root).string() << ":" << i + 1 << ": " << target);
        CHECK(fs::exists(full));
        const std::string rel = fs::relative(full, root).string();
        CHECK(rel.rfind("..", 0) != 0);  // inside the repository
        const std::string anchor = (*it)[2];
        if (!anchor.empty() && full.extension() == ".md" && fs::exists(full)) {
          INFO("anchor " << anchor);
          CHECK(anchors(full).count(anchor.substr(1)) == 1);
        }
      }
  }
  CHECK(links >= 10);
}
