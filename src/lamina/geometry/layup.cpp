#include "lamina/geometry/layup.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <optional>

#include <fmt/format.h>

#include "lamina/core/error.hpp"
#include "lamina/core/text.hpp"

namespace lamina {
namespace {

// UTF-8 spellings the notation accepts (or recognises in order to refuse).
constexpr std::string_view plus_minus = "\xC2\xB1";       // U+00B1
constexpr std::string_view minus_plus = "\xE2\x88\x93";   // U+2213
constexpr std::string_view minus_sign = "\xE2\x88\x92";   // U+2212
constexpr std::string_view degree_sign = "\xC2\xB0";      // U+00B0
constexpr std::string_view subscript_s = "\xE2\x82\x9B";  // U+209B
constexpr std::string_view combining_macron = "\xCC\x84";
constexpr std::string_view combining_overline = "\xCC\x85";

constexpr std::string_view expected_forms =
    "expected a lay-up such as \"[0_4/90_4]s\", \"[0/90]2s\" or \"[0]16\"";

// More plies than any laminate has; it keeps a mistyped count from exhausting memory.
constexpr std::size_t max_plies = 10000;
// Deeper than any lay-up is written; the parser recurses once per level, and
// 100,000 nested "(" overflowed the stack (found by fuzz/).
constexpr int max_group_depth = 16;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

// Recursive-descent parser of the lay-up notation (grammar in layup.hpp).
class LayupParser {
 public:
  LayupParser(std::string_view notation, std::string_view key) : text_(notation), key_(key) {}

  std::vector<double> parse() {
    if (text_.empty()) fail("the lay-up is empty");
    refuse_bar_notation();
    skip_space();
    std::vector<double> angles;
    if (consume("[")) {
      angles = parse_sequence();
      skip_space();
      if (!consume("]")) fail(fmt::format("expected \"/\" or \"]\" {}", where()));
      const std::size_t suffix_start = pos_;
      const auto [count, symmetric] = parse_group_suffix();
      skip_space();
      if (pos_ != text_.size())
        fail(fmt::format("unknown suffix \"{}\"", trim(text_.substr(suffix_start))));
      angles = expand(angles, count, symmetric);
    } else {
      angles = parse_sequence();
      skip_space();
      if (pos_ != text_.size()) {
        if (rest().front() == ']') fail("a \"]\" without its \"[\"");
        fail(
            fmt::format("unexpected \"{}\" (a suffix such as \"s\" or \"2\" needs brackets, "
                        "e.g. \"[0/90]s\")",
                        rest()));
      }
    }
    return angles;
  }

 private:
  [[noreturn]] void fail(std::string_view what) const {
    throw InputError(fmt::format("{}: \"{}\": {}; {}", key_, text_, what, expected_forms));
  }

  void refuse_bar_notation() const {
    const std::string l = lower(text_);
    if (l.find("bar") != std::string::npos || l.find("overline") != std::string::npos ||
        l.find(combining_macron) != std::string::npos ||
        l.find(combining_overline) != std::string::npos)
      fail(
          "the bar notation (a middle ply shared by both halves) is not supported; write the "
          "plies out instead, e.g. \"[0/90/0]\" for \"[0/90_bar]s\"");
  }

  std::string_view rest() const { return text_.substr(pos_); }
  // Where the parser stands, for messages: at "the rest", or at the end.
  std::string where() const {
    return pos_ == text_.size() ? "at the end" : fmt::format("at \"{}\"", rest());
  }
  bool at(std::string_view s) const { return rest().starts_with(s); }
  bool consume(std::string_view s) {
    if (!at(s)) return false;
    pos_ += s.size();
    return true;
  }
  void skip_space() {
    while (pos_ < text_.size() && is_blank(text_[pos_])) ++pos_;
  }

  // A digit 0-9 in ASCII or as a Unicode subscript (U+2080-U+2089), consumed.
  std::optional<int> consume_digit(bool ascii_allowed) {
    if (ascii_allowed && pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9')
      return text_[pos_++] - '0';
    const std::string_view r = rest();
    if (r.size() >= 3 && r[0] == '\xE2' && r[1] == '\x82') {
      const auto third = static_cast<unsigned char>(r[2]);
      if (third >= 0x80 && third <= 0x89) {
        pos_ += 3;
        return third - 0x80;
      }
    }
    return std::nullopt;
  }

  // A run of digits; nullopt when there is none.
  std::optional<std::size_t> parse_count(bool ascii_allowed) {
    const std::size_t start = pos_;
    std::size_t value = 0;
    bool any = false;
    while (const auto d = consume_digit(ascii_allowed)) {
      any = true;
      value = std::min<std::size_t>(value * 10 + static_cast<std::size_t>(*d), max_plies + 1);
    }
    if (!any) return std::nullopt;
    const std::string_view digits = text_.substr(start, pos_ - start);
    if (value == 0) fail(fmt::format("a count of {} plies", digits));
    if (value > max_plies)
      fail(fmt::format("a count of {} is more than the {} plies allowed", digits, max_plies));
    return value;
  }

  // After a group's closing bracket: [count] [s | T], the count as N, _N, _{N}
  // or subscript digits. A plain N is unambiguous here, unlike after an angle.
  std::pair<std::size_t, bool> parse_group_suffix() {
    skip_space();
    const bool underscore = consume("_");
    const bool brace = underscore && consume("{");
    const auto count = parse_count(true);
    const bool symmetric = consume("s") || consume("S") || consume(subscript_s);
    const bool total = !symmetric && consume("T");
    if (brace && !consume("}")) fail(fmt::format("expected \"}}\" {}", where()));
    if (underscore && !count && !symmetric && !total)
      fail(fmt::format("\"_\" after a group needs a count or \"s\", {}", where()));
    return {count.value_or(1), symmetric};
  }

  std::vector<double> expand(const std::vector<double>& group, std::size_t count, bool symmetric) {
    if (group.size() * count * (symmetric ? 2 : 1) > max_plies)
      fail(fmt::format("more than the {} plies allowed", max_plies));
    std::vector<double> out;
    for (std::size_t i = 0; i < count; ++i) out.insert(out.end(), group.begin(), group.end());
    if (symmetric) out.insert(out.end(), out.rbegin(), out.rend());
    return out;
  }

  std::vector<double> parse_sequence() {
    std::vector<double> out;
    do {
      skip_space();
      const auto element = parse_element();
      if (out.size() + element.size() > max_plies)
        fail(fmt::format("more than the {} plies allowed", max_plies));
      out.insert(out.end(), element.begin(), element.end());
      skip_space();
    } while (consume("/"));
    return out;
  }

  std::vector<double> parse_element() {
    for (const auto& [open, close] : {std::pair{"(", ")"}, std::pair{"[", "]"}}) {
      if (!consume(open)) continue;
      if (++depth_ > max_group_depth)
        fail(fmt::format("groups nested more than {} deep", max_group_depth));
      const auto inner = parse_sequence();
      --depth_;
      skip_space();
      if (!consume(close)) fail(fmt::format("expected \"/\" or \"{}\" {}", close, where()));
      const auto [count, symmetric] = parse_group_suffix();
      return expand(inner, count, symmetric);
    }
    return parse_angle_with_count();
  }

  // [sign] number [degree sign] [_N | _{N} | subscript N]
  std::vector<double> parse_angle_with_count() {
    const std::size_t start = pos_;
    // +/- is recognised before "+" alone: "+" is never an angle, so "+/-45" is
    // unambiguous although "/" also separates plies.
    enum class Sign { plus, minus, plus_minus, minus_plus } sign = Sign::plus;
    if (consume(plus_minus) || consume("+-") || consume("+/-")) {
      sign = Sign::plus_minus;
    } else if (consume(minus_plus) || consume("-+")) {
      sign = Sign::minus_plus;
    } else if (consume("-") || consume(minus_sign)) {
      sign = Sign::minus;
    } else {
      consume("+");
    }
    skip_space();
    const std::size_t number_start = pos_;
    while (pos_ < text_.size() &&
           ((text_[pos_] >= '0' && text_[pos_] <= '9') || text_[pos_] == '.'))
      ++pos_;
    const std::string_view number = text_.substr(number_start, pos_ - number_start);
    if (number.empty()) fail(fmt::format("expected a ply angle {}", where()));
    double value = 0.0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
    if (ec != std::errc() || end != number.data() + number.size())
      fail(fmt::format("\"{}\" is not a number", number));
    if (number.size() > 1 && number[0] == '0' && number[1] >= '0' && number[1] <= '9')
      fail(
          fmt::format("\"{}\" is ambiguous: write \"0_{}\" for {} plies at 0 degrees (a "
                      "count follows \"_\")",
                      number, number.substr(1), number.substr(1)));
    consume(degree_sign);
    std::optional<std::size_t> count;
    if (consume("_")) {
      const bool brace = consume("{");
      count = parse_count(true);
      if (!count)
        fail(fmt::format("\"_\" after \"{}\" needs a ply count, e.g. \"{}_4\"", number, number));
      if (brace && !consume("}")) fail(fmt::format("expected \"}}\" {}", where()));
    } else {
      count = parse_count(false);
    }
    const std::string_view written = text_.substr(start, pos_ - start);
    if (count && (sign == Sign::plus_minus || sign == Sign::minus_plus))
      fail(
          fmt::format("\"{}\" is ambiguous: write \"({})_{}\" for the pair repeated, or each "
                      "angle with its own count",
                      written, text_.substr(start, number_start - start + number.size()), *count));
    const double a =
        normalise_angle(sign == Sign::minus || sign == Sign::minus_plus ? -value : value);
    std::vector<double> one;
    if (sign == Sign::plus_minus || sign == Sign::minus_plus)
      one = {a, normalise_angle(-a)};
    else
      one = {a};
    return expand(one, count.value_or(1), false);
  }

  std::string_view text_;
  std::string_view key_;
  std::size_t pos_ = 0;
  int depth_ = 0;  ///< groups open around pos_
};

}  // namespace

// Angles are fibre directions, so theta and theta + 180 are the same ply;
// (-90, 90] is the range docs/physics.md 1 measures them in.
double normalise_angle(double degrees) {
  double a = std::fmod(degrees, 180.0);
  if (a > 90.0) a -= 180.0;
  if (a <= -90.0) a += 180.0;
  // Subtracting 180 leaves binary noise (190.1 -> 10.099999999999994); rounding
  // to 1e-9 degrees gives back the double the user would have typed.
  a = std::round(a * 1e9) / 1e9;
  return a == 0.0 ? 0.0 : a;  // no "-0"
}

bool same_angle(double a, double b) { return std::abs(a - b) < 1e-9; }

std::string format_angle(double degrees) {
  std::string s = fmt::format("{:.6f}", degrees);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

Layup parse_layup(std::string_view notation, std::string_view key_for_errors) {
  const std::string_view trimmed = trim(notation);
  LayupParser parser(trimmed, key_for_errors);
  return Layup{.notation = std::string(trimmed), .angles = parser.parse()};
}

std::string to_string(const Layup& layup) {
  std::string out;
  for (std::size_t i = 0; i < layup.angles.size(); ++i) {
    if (i > 0) out += '/';
    out += format_angle(layup.angles[i]);
  }
  return out;
}

bool maps_onto_itself_under_mirrors(const Layup& layup) {
  // A mirror across x = 0 or y = 0 maps theta to -theta; in (-90, 90] only 0
  // and 90 equal their own negatives modulo 180 (docs/physics.md 6).
  return std::all_of(layup.angles.begin(), layup.angles.end(), [](double a) {
    const double r = normalise_angle(a);
    return same_angle(r, 0.0) || same_angle(r, 90.0);
  });
}

}  // namespace lamina
