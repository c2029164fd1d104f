#include "lamina/run/study_members.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "lamina/io/json_path.hpp"
#include "lamina/setup/case_writer.hpp"

namespace lamina {
namespace {

// The resolved case without its first line (which names the version).
std::string case_body(const std::string& text) {
  const auto eol = text.find('\n');
  return eol == std::string::npos ? "" : text.substr(eol + 1);
}

}  // namespace

std::string velocity_folder(double v) { return fmt::format("v{:g}", v); }

std::optional<nlohmann::json> read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return std::nullopt;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
}

bool member_done(const std::filesystem::path& dir, const Case& c) {
  const auto summary = read_json(dir / "summary.json");
  if (!summary || summary->value("status", "") != "completed") return false;
  std::ifstream in(dir / "case.resolved.toml");
  if (!in) return false;
  std::stringstream text;
  text << in.rdbuf();
  // Both with a one-line header, which case_body drops.
  return case_body(text.str()) == case_body(write_case_toml(c, "resolved"));
}

double json_number(const nlohmann::json& j, std::initializer_list<const char*> path,
                   double fallback) {
  const nlohmann::json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return fallback;
    node = &(*node)[key];
  }
  if (node->is_boolean()) return node->get<bool>() ? 1.0 : 0.0;
  return node->is_number() ? node->get<double>() : fallback;
}

double total_delaminated_area(const nlohmann::json& summary, double missing) {
  const nlohmann::json& list = json_at(summary, {"damage", "interfaces"});
  if (!list.is_array()) return missing;
  double sum = 0.0;
  for (const auto& i : list) sum += i.value("area_mm2", 0.0);
  return sum;
}

}  // namespace lamina
