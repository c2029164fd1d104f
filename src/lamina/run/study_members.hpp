#pragma once
/// What every study (sweep, validate, ballistic) does with its members: one
/// folder per impact velocity, a member skipped when it already completed
/// with the case it would run now (which is how a study resumes), and the
/// numbers read back from its summary.json.
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "lamina/setup/case.hpp"

namespace lamina {

/// The member folder's name for impact speed v (m/s): "v600", "v612.5".
std::string velocity_folder(double v);

/// The JSON document in `file`; nullopt when it is missing or does not parse
/// (a damaged summary: the member runs again).
std::optional<nlohmann::json> read_json(const std::filesystem::path& file);

/// The member in `dir` completed with exactly the case `c` (its
/// case.resolved.toml less the version line equals c's).
bool member_done(const std::filesystem::path& dir, const Case& c);

/// The number at `path` in `j` (a boolean as 0 or 1); `fallback` when a key
/// is missing or the value is not a number.
double json_number(const nlohmann::json& j, std::initializer_list<const char*> path,
                   double fallback = NAN);

/// The delaminated areas of every interface of a run's summary added (mm2);
/// `missing` when the summary has no list of interfaces.
double total_delaminated_area(const nlohmann::json& summary, double missing = NAN);

}  // namespace lamina
