#pragma once
/// "Did you mean" for the case reader's messages: the name of a list nearest
/// to a misspelt one, and a list of names as a message writes it. Internal to
/// setup/case_reader.
#include <algorithm>
#include <cstddef>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace lamina::reader {

/// Optimal-string-alignment distance, case-insensitive: a swap of two
/// neighbouring letters ("modle") costs one edit, as people make that typo.
std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate nearest to `word`, if it is near enough to be a typo of it.
template <class Strings>
std::optional<std::string> closest(std::string_view word, const Strings& candidates) {
  const std::size_t limit = std::clamp<std::size_t>(word.size() / 3, 1, 3);
  std::optional<std::string> best;
  std::size_t best_distance = limit + 1;
  for (const auto& c : candidates) {
    std::string_view candidate = c;
    // The length difference bounds the distance from below; skipping saves
    // the quadratic table for long garbage keys.
    if (std::max(word.size(), candidate.size()) - std::min(word.size(), candidate.size()) > limit)
      continue;
    std::size_t d = edit_distance(word, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = std::string(c);
    }
  }
  return best;
}

/// `"a", "b" or "c"`.
template <class Strings>
std::string quoted_list(const Strings& names, std::string_view last_joint = " or ") {
  std::string out;
  std::size_t i = 0;
  for (const auto& n : names) {
    if (i > 0) out += (i + 1 == std::size(names)) ? std::string(last_joint) : std::string(", ");
    out += fmt::format("\"{}\"", n);
    ++i;
  }
  return out;
}

}  // namespace lamina::reader
