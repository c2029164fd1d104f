// The layers of docs/architecture.md, checked: every `#include "lamina/..."`
// of a source folder names a folder that this one may include. A new folder
// fails here until it is given its place (and docs/architecture.md says so).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// What each folder of src/lamina may include besides itself: the table of
// docs/architecture.md, lowest layer first.
const std::map<std::string, std::set<std::string>>& allowed() {
  static const std::map<std::string, std::set<std::string>> table = {
      {"core", {}},
      {"io", {"core"}},
      {"particles", {"core"}},
      {"neighbours", {"core", "particles"}},
      {"sph", {"core", "particles", "neighbours"}},
      {"geometry", {"core", "particles"}},
      {"parallel", {"core", "particles"}},
      {"materials", {"core"}},
      {"damage", {"core", "materials"}},
      {"solver",
       {"core", "particles", "neighbours", "sph", "geometry", "parallel", "materials", "damage"}},
      {"setup",
       {"core", "io", "particles", "geometry", "parallel", "materials", "damage", "solver"}},
      {"analysis",
       {"core", "io", "particles", "geometry", "parallel", "materials", "damage", "solver",
        "setup"}},
      {"run",
       {"core", "io", "particles", "neighbours", "sph", "geometry", "parallel", "materials",
        "damage", "solver", "setup", "analysis"}},
      {"app", {"core", "io", "parallel", "setup", "run"}},
  };
  return table;
}

struct Include {
  fs::path file;
  int line = 0;
  std::string folder;  // the included file's folder under lamina/
};

// The lamina includes of one source file. (Plain string search, not
// std::regex: GCC 12 warns inside <regex> under the sanitizer build's -O1.)
std::vector<Include> includes_of(const fs::path& file) {
  std::vector<Include> found;
  std::ifstream in(file);
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    const std::size_t hash = text.find_first_not_of(" \t");
    if (hash == std::string::npos || text[hash] != '#') continue;
    const std::size_t directive = text.find("include", hash);
    const std::size_t start = text.find("\"lamina/", hash);
    if (directive == std::string::npos || start == std::string::npos || start < directive) continue;
    const std::size_t folder_begin = start + 8;
    const std::size_t slash = text.find('/', folder_begin);
    if (slash == std::string::npos) continue;
    found.push_back({file, line, text.substr(folder_begin, slash - folder_begin)});
  }
  return found;
}

const fs::path source_root() { return fs::path(LAMINA_SOURCE_DIR) / "src" / "lamina"; }

TEST(Layers, EverySourceFolderHasItsPlace) {
  for (const auto& entry : fs::directory_iterator(source_root())) {
    if (!entry.is_directory()) continue;
    const std::string folder = entry.path().filename().string();
    EXPECT_TRUE(allowed().contains(folder))
        << "src/lamina/" << folder << " is not a layer of docs/architecture.md";
  }
}

TEST(Layers, NoIncludeRunsBackUpALayer) {
  std::size_t checked = 0;
  for (const auto& entry : fs::recursive_directory_iterator(source_root())) {
    const fs::path& path = entry.path();
    if (!entry.is_regular_file()) continue;
    const std::string ext = path.extension().string();
    if (ext != ".hpp" && ext != ".cpp" && ext != ".in") continue;
    const std::string folder = path.parent_path().filename().string();
    const auto rule = allowed().find(folder);
    if (rule == allowed().end()) continue;  // reported by EverySourceFolderHasItsPlace
    for (const Include& inc : includes_of(path)) {
      ++checked;
      EXPECT_TRUE(inc.folder == folder || rule->second.contains(inc.folder))
          << fs::relative(inc.file, source_root()).string() << ":" << inc.line << " includes "
          << inc.folder << "/, which " << folder << "/ may not (docs/architecture.md)";
    }
  }
  // The scan found the sources: a broken path must not pass as "no violations".
  EXPECT_GT(checked, 100u);
}

TEST(Layers, TheTableHasNoCycle) {
  // Each folder's allowed set must be a strict subset of the layers below:
  // a depth-first walk that meets a folder on its own path is a cycle.
  std::map<std::string, int> state;  // 0 new, 1 on the path, 2 done
  std::function<bool(const std::string&)> acyclic = [&](const std::string& folder) {
    if (state[folder] == 1) return false;
    if (state[folder] == 2) return true;
    state[folder] = 1;
    for (const std::string& below : allowed().at(folder)) {
      EXPECT_TRUE(allowed().contains(below)) << folder << " may include unknown " << below;
      if (allowed().contains(below) && !acyclic(below)) return false;
    }
    state[folder] = 2;
    return true;
  };
  for (const auto& [folder, _] : allowed())
    EXPECT_TRUE(acyclic(folder)) << "cycle through " << folder;
}

}  // namespace
