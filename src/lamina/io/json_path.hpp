#pragma once
/// One value deep in a JSON document (a run's summary.json, a study's
/// validation.json), found by its path of object keys; and a number written
/// as one, or as null when it is not finite.
#include <cmath>
#include <initializer_list>
#include <nlohmann/json.hpp>

namespace lamina {

/// j[path[0]][path[1]]..., or a null value when a key is missing or a step
/// is not an object: the readers of older or partial summaries show "-" for
/// what a run did not write instead of throwing.
inline const nlohmann::json& json_at(const nlohmann::json& j,
                                     std::initializer_list<const char*> path) {
  static const nlohmann::json null_json;
  const nlohmann::json* n = &j;
  for (const char* key : path) {
    if (!n->is_object() || !n->contains(key)) return null_json;
    n = &(*n)[key];
  }
  return *n;
}

/// x, or null when x is NaN or infinite (nlohmann writes a NaN as null
/// anyway; this says so where a value can be missing).
inline nlohmann::ordered_json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nlohmann::ordered_json(nullptr);
}

}  // namespace lamina
