#include "lamina/analysis/damage_maps.hpp"

#include <cairo.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lamina/core/error.hpp"
#include "lamina/damage/chang_chang.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/setup/case_reader.hpp"
#include "lamina/setup/model.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;

// The palette docs/outputs.md documents, written out here rather than taken from the
// code under test.
constexpr MapColour red{0xd6, 0x27, 0x28};     // fibre tension
constexpr MapColour purple{0x94, 0x67, 0xbd};  // fibre compression
constexpr MapColour blue{0x1f, 0x77, 0xb4};    // matrix cracking
constexpr MapColour orange{0xff, 0x7f, 0x0e};  // matrix crushing
constexpr MapColour green{0x2c, 0xa0, 0x2c};   // delamination
constexpr MapColour grey{0xd4, 0xd4, 0xd4};    // intact
constexpr MapColour white{0xff, 0xff, 0xff};

std::string hex(MapColour c) {
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", c.r, c.g, c.b);
  return text;
}

// A PNG read back through cairo's own decoder.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint32_t> pixels;

  MapColour at(int column, int row) const {
    const std::uint32_t p = pixels[static_cast<std::size_t>(row) * width + column];
    return {static_cast<std::uint8_t>(p >> 16), static_cast<std::uint8_t>(p >> 8),
            static_cast<std::uint8_t>(p)};
  }
  // Pixels of exactly this colour in rows [row_begin, row_end).
  int count(MapColour c, int row_begin = 0, int row_end = std::numeric_limits<int>::max()) const {
    int n = 0;
    for (int r = std::max(0, row_begin); r < std::min(height, row_end); ++r)
      for (int k = 0; k < width; ++k) n += at(k, r) == c;
    return n;
  }
};

Image read_png(const fs::path& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  Image image;
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    ADD_FAILURE() << path << ": " << cairo_status_to_string(cairo_surface_status(s));
    cairo_surface_destroy(s);
    return image;
  }
  image.width = cairo_image_surface_get_width(s);
  image.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  for (int r = 0; r < image.height; ++r) {
    const auto* line = reinterpret_cast<const std::uint32_t*>(data + r * stride);
    image.pixels.insert(image.pixels.end(), line, line + image.width);
  }
  cairo_surface_destroy(s);
  return image;
}

// The colour drawn where the plate point x (m) lands in a view.
MapColour colour_at(const Image& image, const MapFrame& frame, const Vec3& x) {
  const auto [column, row] = frame.pixel(x);
  return image.at(static_cast<int>(std::floor(column)), static_cast<int>(std::floor(row)));
}

// The target particle whose initial position is nearest to x (m).
std::size_t nearest_target(const ParticleStore& s, const Vec3& x) {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.owned(); ++i) {
    if (s.body[i] != 1) continue;
    const double d = norm(s.initial_position[i] - x);
    if (d < best_d) {
      best = i;
      best_d = d;
    }
  }
  return best;
}

Vec3 mirrored(const Vec3& x, bool in_x, bool in_y) {
  return {in_x ? -x.x : x.x, in_y ? -x.y : x.y, x.z};
}

class DamageMapsTest : public ::testing::Test {
 protected:
  static constexpr double dp = 0.16e-3;

  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("lamina-maps-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    const std::string text = read_file(fs::path(LAMINA_SOURCE_DIR) / "cases/paper-coarse-600.toml");
    model_ = build_model(parse_case(text, "t.toml", {"target.size=[0.004, 0.004, 0.0016]"}));
    ParticleStore& s = model_.store;
    // The lattice of this 4.16 x 4.16 x 1.6 mm plate: x, y = 0.08 + 0.16 k mm,
    // z = -(k + 0.5) 0.16 mm; layers 2 and 7 are the interlayers.
    front_ = nearest_target(s, {1.2e-3, 0.56e-3, -0.08e-3});
    s.damage[front_] = matrix_cracking;
    back_ = nearest_target(s, {0.88e-3, 1.68e-3, -1.52e-3});
    s.damage[back_] = fiber_tension;
    n_section_ = nearest_target(s, {0.08e-3, 1.04e-3, -0.72e-3});
    s.damage[n_section_] = fiber_compression | matrix_cracking;
    s.shear_share[n_section_] = {0.0f, 0.8f, 0.1f, 0.0f, 0.0f};
    p_section_ = nearest_target(s, {0.72e-3, 0.08e-3, -0.88e-3});
    s.damage[p_section_] = matrix_crushing;
    s.shear_share[p_section_] = {0.0f, 0.0f, 0.0f, 0.3f, 0.0f};
    column_top_ = nearest_target(s, {0.40e-3, 1.36e-3, -0.56e-3});
    s.damage[column_top_] = matrix_crushing;
    column_bottom_ = nearest_target(s, {0.40e-3, 1.36e-3, -1.36e-3});
    s.damage[column_bottom_] = fiber_tension;
    delaminated_ = nearest_target(s, {1.52e-3, 1.52e-3, -0.40e-3});
    s.damage[delaminated_] = delamination;
    s.shear_share[delaminated_] = {0.0f, 0.0f, 0.0f, 0.0f, 0.9f};
    intact_ = nearest_target(s, {1.84e-3, 0.24e-3, -0.08e-3});
    options_.title = "600 m/s, 0.8 us after contact";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  Vec3 x0(std::size_t i) const { return model_.store.initial_position[i]; }
  MapFrame frame(const std::string& view) const {
    return damage_map_frame(model_.store, model_, view, options_);
  }
  fs::path file(const std::string& view) const { return dir_ / (view + "_t0.80us.png"); }
  // The colour at x and at its three mirror images in a view seen as x-y.
  void expect_everywhere(const Image& image, const MapFrame& f, const Vec3& x, MapColour c,
                         const std::string& what) const {
    for (bool in_x : {false, true})
      for (bool in_y : {false, true})
        EXPECT_EQ(hex(colour_at(image, f, mirrored(x, in_x, in_y))), hex(c))
            << what << " mirrored in x " << in_x << ", in y " << in_y;
  }

  fs::path dir_;
  Model model_;
  MapOptions options_;
  std::size_t front_ = 0, back_ = 0, n_section_ = 0, p_section_ = 0, column_top_ = 0,
              column_bottom_ = 0, delaminated_ = 0, intact_ = 0;
};

TEST_F(DamageMapsTest, SeverityOrderAndPalette) {
  EXPECT_EQ(most_severe_mode(0), -1);
  EXPECT_EQ(most_severe_mode(matrix_cracking | fiber_tension), 0);
  EXPECT_EQ(most_severe_mode(matrix_cracking | fiber_compression), 1);
  EXPECT_EQ(most_severe_mode(matrix_crushing | delamination | matrix_cracking), 4);
  EXPECT_EQ(most_severe_mode(matrix_crushing | matrix_cracking), 3);
  EXPECT_EQ(most_severe_mode(matrix_cracking), 2);
  const std::vector<MapColour> palette{red, purple, blue, orange, green};
  for (int mode = 0; mode < damage_mode_count; ++mode)
    EXPECT_EQ(hex(damage_mode_colour(mode)), hex(palette[static_cast<std::size_t>(mode)]));
  EXPECT_EQ(hex(intact_colour), hex(grey));
  EXPECT_EQ(hex(shear_share_colour(0.0)), "#440154");
  EXPECT_EQ(hex(shear_share_colour(1.0)), "#fde725");
  EXPECT_EQ(hex(shear_share_colour(2.0)), "#fde725") << "clamped";
}

TEST_F(DamageMapsTest, WritesEveryViewAtTheExpectedSize) {
  const auto paths = write_damage_maps(model_.store, model_, dir_, "t0.80us", options_);
  const std::vector<std::string> views{
      "front",          "back",           "n_section",       "p_section",      "projected",
      "delamination_0", "delamination_1", "shear_n_section", "shear_p_section"};
  EXPECT_EQ(damage_map_views(model_), views);
  ASSERT_EQ(paths.size(), views.size());
  const double plate_px = 4.16 * options_.pixels_per_mm;  // 166.4 px
  for (std::size_t k = 0; k < views.size(); ++k) {
    EXPECT_EQ(paths[k], file(views[k]));
    ASSERT_TRUE(fs::exists(paths[k])) << paths[k];
    const Image image = read_png(paths[k]);
    const MapFrame f = frame(views[k]);
    EXPECT_EQ(image.width, f.width) << views[k];
    EXPECT_EQ(image.height, f.height) << views[k];
    EXPECT_GE(image.width, 400) << views[k] << ": room for the legend";
    EXPECT_LE(image.width, 2400) << views[k];
    EXPECT_NEAR(f.plot_width, plate_px, 1.0) << views[k];
    const bool section = views[k].find("section") != std::string::npos;
    const double plot_height = section ? 1.6 * options_.pixels_per_mm : plate_px;
    EXPECT_NEAR(f.plot_height, plot_height, 1.0) << views[k];
    EXPECT_GE(image.height, f.plot_height + 120) << views[k] << ": title, axes, legend, scale bar";
    EXPECT_LE(image.height, f.plot_height + 300) << views[k];
  }
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().extension(), ".png") << "no temporary file left: " << entry.path();
}

TEST_F(DamageMapsTest, FrontFaceShowsTheDamagedParticleAndItsMirrorImages) {
  write_damage_maps(model_.store, model_, dir_, "t0.80us", options_);
  const Image image = read_png(file("front"));
  const MapFrame f = frame("front");
  expect_everywhere(image, f, x0(front_), blue, "matrix cracking on the front face");
  expect_everywhere(image, f, x0(intact_), grey, "an intact front-face particle");
  EXPECT_EQ(hex(colour_at(image, f, x0(back_))), hex(grey)) << "back-face damage is not in front";

  // The four blue squares lie where the scale puts them: measured on the
  // image, independent of MapFrame::pixel.
  const int plot_end = f.plot_top + f.plot_height;
  double left_sum = 0.0, right_sum = 0.0;
  int left_n = 0, right_n = 0;
  const int centre = f.plot_left + f.plot_width / 2;
  for (int r = f.plot_top; r < plot_end; ++r)
    for (int c = f.plot_left; c < f.plot_left + f.plot_width; ++c)
      if (image.at(c, r) == blue) {
        (c < centre ? left_sum : right_sum) += c;
        ++(c < centre ? left_n : right_n);
      }
  ASSERT_GT(left_n, 0);
  ASSERT_GT(right_n, 0);
  const double separation = right_sum / right_n - left_sum / left_n;
  EXPECT_NEAR(separation, 2.0 * x0(front_).x * 1e3 * options_.pixels_per_mm, 1.5);
  // Squares of dp = 6.4 px, each 6 or 7 px wide as the edges fall.
  EXPECT_GE(left_n + right_n, 4 * 6 * 6);
  EXPECT_LE(left_n + right_n, 4 * 7 * 7);

  // The legend (below the plot) shows every mode's colour and the grey, even
  // the modes that no front-face particle has.
  for (MapColour c : {red, purple, green, orange, blue, grey})
    EXPECT_GE(image.count(c, plot_end), 100) << "legend swatch " << hex(c);
  EXPECT_EQ(hex(image.at(2, 2)), hex(white)) << "white background";
}

TEST_F(DamageMapsTest, BackFaceAndSectionsShowTheirParticles) {
  write_damage_maps(model_.store, model_, dir_, "t0.80us", options_);
  {
    const Image image = read_png(file("back"));
    expect_everywhere(image, frame("back"), x0(back_), red, "fibre tension on the back face");
    EXPECT_EQ(hex(colour_at(image, frame("back"), x0(front_))), hex(grey));
  }
  {
    // N-section: seen as y-z, mirrored in y only; the most severe of the two
    // modes (fibre compression over matrix cracking) shows.
    const Image image = read_png(file("n_section"));
    const MapFrame f = frame("n_section");
    EXPECT_EQ(f.horizontal_axis, 1);
    EXPECT_EQ(f.vertical_axis, 2);
    for (bool in_y : {false, true})
      EXPECT_EQ(hex(colour_at(image, f, mirrored(x0(n_section_), false, in_y))), hex(purple));
    EXPECT_EQ(hex(colour_at(image, f, {0.0, -0.24e-3, -0.08e-3})), hex(grey));
    EXPECT_EQ(hex(colour_at(image, f, {0.0, 1.52e-3, -0.40e-3})), hex(grey))
        << "the delaminated particle is not in the N-section";
  }
  {
    const Image image = read_png(file("p_section"));
    const MapFrame f = frame("p_section");
    EXPECT_EQ(f.horizontal_axis, 0);
    for (bool in_x : {false, true})
      EXPECT_EQ(hex(colour_at(image, f, mirrored(x0(p_section_), in_x, false))), hex(orange));
    EXPECT_EQ(image.count(purple, 0, f.plot_top + f.plot_height), 0)
        << "the N-section's particle lies 1 mm off the P-section";
  }
}

TEST_F(DamageMapsTest, ProjectedViewShowsTheMostSevereModeOfEachColumn) {
  write_damage_maps(model_.store, model_, dir_, "t0.80us", options_);
  const Image image = read_png(file("projected"));
  const MapFrame f = frame("projected");
  // Crushing at layer 3 and fibre tension at layer 8 of one column: red.
  expect_everywhere(image, f, x0(column_top_), red, "column with crushing and fibre tension");
  expect_everywhere(image, f, x0(front_), blue, "column with matrix cracking only");
  expect_everywhere(image, f, x0(delaminated_), green, "column with a delamination only");
  expect_everywhere(image, f, x0(n_section_), purple, "column with fibre compression");
  expect_everywhere(image, f, x0(intact_), grey, "intact column");
}

TEST_F(DamageMapsTest, DelaminationMapsShowTheirInterfaceOnly) {
  // A flag other than delamination on an interlayer particle is not the
  // interface map's business: it stays grey there.
  const std::size_t other = nearest_target(model_.store, {0.56e-3, 0.56e-3, -1.20e-3});
  ASSERT_EQ(model_.store.interface[other], 1);
  model_.store.damage[other] = matrix_cracking;
  write_damage_maps(model_.store, model_, dir_, "t0.80us", options_);
  ASSERT_TRUE(model_.laminate.has_value());
  ASSERT_EQ(model_.laminate->interfaces.size(), 2u);
  EXPECT_EQ(model_.store.interface[delaminated_], 0);
  const Image upper = read_png(file("delamination_0"));
  expect_everywhere(upper, frame("delamination_0"), x0(delaminated_), green, "upper interface");
  const Image lower = read_png(file("delamination_1"));
  const MapFrame f = frame("delamination_1");
  expect_everywhere(lower, f, x0(delaminated_), grey, "lower interface, intact");
  EXPECT_LT(lower.count(green, 0, f.plot_top + f.plot_height), 1);
  expect_everywhere(lower, f, x0(other), grey, "lower interface, matrix flag only");
  EXPECT_EQ(lower.count(blue), 0) << "no matrix-cracking colour, not even in the legend";
  EXPECT_GE(lower.count(green, f.plot_top + f.plot_height), 100) << "legend swatch";
}

TEST_F(DamageMapsTest, ShearMapsColourByTheShareOfTheMostSevereMode) {
  write_damage_maps(model_.store, model_, dir_, "t0.80us", options_);
  const Image n = read_png(file("shear_n_section"));
  const MapFrame fn = frame("shear_n_section");
  const MapColour expected = shear_share_colour(0.8);  // fibre compression's share
  EXPECT_NE(hex(expected), hex(shear_share_colour(0.1)));
  for (bool in_y : {false, true})
    EXPECT_EQ(hex(colour_at(n, fn, mirrored(x0(n_section_), false, in_y))), hex(expected));
  EXPECT_EQ(hex(colour_at(n, fn, {0.0, -0.24e-3, -0.08e-3})), hex(grey));
  // Below the plot, a colour bar runs through the whole scale.
  std::set<std::uint32_t> scale;
  for (int k = 0; k <= 4000; ++k) {
    const MapColour c = shear_share_colour(k / 4000.0);
    scale.insert((std::uint32_t{c.r} << 16) | (std::uint32_t{c.g} << 8) | c.b);
  }
  int on_scale = 0;
  for (int r = fn.plot_top + fn.plot_height; r < n.height; ++r)
    for (int c = 0; c < n.width; ++c) {
      const MapColour p = n.at(c, r);
      on_scale += scale.count((std::uint32_t{p.r} << 16) | (std::uint32_t{p.g} << 8) | p.b) > 0;
    }
  EXPECT_GE(on_scale, 1500);
  const Image p = read_png(file("shear_p_section"));
  const MapFrame fp = frame("shear_p_section");
  EXPECT_EQ(hex(colour_at(p, fp, x0(p_section_))), hex(shear_share_colour(0.3)));
  EXPECT_EQ(p.count(orange, 0, fp.plot_top + fp.plot_height), 0) << "no mode colours here";
}

TEST_F(DamageMapsTest, DeformedMapsDrawCurrentPositionsAndTheProjectile) {
  ParticleStore& s = model_.store;
  s.position[front_].y += 2.0 * dp;  // now over the lattice site two rows up
  options_.deformed = true;
  write_damage_maps(s, model_, dir_, "t0.80us", options_);
  const Image front = read_png(file("front"));
  const MapFrame f = frame("front");
  EXPECT_EQ(hex(colour_at(front, f, s.position[front_])), hex(blue));
  EXPECT_EQ(hex(colour_at(front, f, x0(front_))), hex(white)) << "nothing is left there";
  EXPECT_EQ(hex(colour_at(front, f, mirrored(s.position[front_], true, true))), hex(blue));

  // The projectile sits above the plate: the deformed sections grow to hold it
  // (at most 2 mm above the front face) and draw it dark grey.
  const MapFrame n = frame("n_section");
  EXPECT_GT(n.vertical_max, 0.0);
  EXPECT_LE(n.vertical_max, 2e-3 + 1e-12);
  const Image section = read_png(file("n_section"));
  EXPECT_GE(section.count(projectile_colour, n.plot_top, n.plot_top + n.plot_height), 50);
  options_.deformed = false;
  EXPECT_EQ(frame("n_section").vertical_max, 0.0);
}

TEST_F(DamageMapsTest, WideImagesAreCappedAndBadInputRefused) {
  options_.pixels_per_mm = 1000.0;
  const MapFrame f = frame("front");
  EXPECT_LE(f.width, 2400);
  EXPECT_LT(f.pixels_per_mm, 1000.0);
  EXPECT_NEAR(f.plot_width, 4.16 * f.pixels_per_mm, 1.0);
  EXPECT_THROW(frame("side"), std::invalid_argument);
  options_.pixels_per_mm = 0.0;
  EXPECT_THROW(frame("front"), std::invalid_argument);
}

class DamageMapsHistoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("lamina-history-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

TEST_F(DamageMapsHistoryTest, DrawsOnePanelPerQuantityWithItsLines) {
  std::string csv =
      "# lamina history of case \"t\"; SI units\n"
      "time_s,dt_s,step,kinetic_energy_J,internal_energy_J,contact_energy_J,total_energy_J,"
      "projectile_velocity_z_m_s,some_later_column,delaminated_area_mm2\n";
  for (int k = 0; k <= 40; ++k) {
    const double t = k * 0.1e-6;
    const double v = -600.0 + 50.0 * k / 40.0;
    const double kinetic = 2.5 - 1.0 * k / 40.0;
    char row[256];
    std::snprintf(row, sizeof row, "%.9g,1e-9,%d,%.9g,%.9g,0.01,2.51,%.9g,7,%.9g\n", t, k, kinetic,
                  2.5 - kinetic, v, 0.2 * k);
    csv += row;
  }
  write_file_atomically(dir_ / "history.csv", csv);
  write_history_plot(dir_ / "history.csv", dir_ / "history.png", "600 m/s");
  const Image full = read_png(dir_ / "history.png");
  EXPECT_EQ(full.width, 960);
  // Every series' colour, from the lines and the legends (Tableau 10 order).
  for (MapColour c : {blue, orange, green, red}) EXPECT_GE(full.count(c), 20) << hex(c);

  // Without velocity and area columns only the energy panel remains.
  write_file_atomically(dir_ / "short.csv", "time_s,kinetic_energy_J\n0,1\n1e-6,0.5\n");
  write_history_plot(dir_ / "short.csv", dir_ / "short.png", "");
  const Image short_plot = read_png(dir_ / "short.png");
  EXPECT_EQ(short_plot.width, 960);
  EXPECT_LT(short_plot.height * 2, full.height) << "one panel instead of three";
  EXPECT_GE(short_plot.count(blue), 20);
}

TEST_F(DamageMapsHistoryTest, RefusesMalformedFiles) {
  write_file_atomically(dir_ / "ragged.csv", "time_s,kinetic_energy_J\n0,1\n1e-6\n");
  EXPECT_THROW(write_history_plot(dir_ / "ragged.csv", dir_ / "a.png", ""), IoError);
  write_file_atomically(dir_ / "word.csv", "time_s,kinetic_energy_J\n0,abc\n");
  EXPECT_THROW(write_history_plot(dir_ / "word.csv", dir_ / "a.png", ""), IoError);
  write_file_atomically(dir_ / "no_time.csv", "kinetic_energy_J\n1\n");
  EXPECT_THROW(write_history_plot(dir_ / "no_time.csv", dir_ / "a.png", ""), IoError);
  EXPECT_THROW(write_history_plot(dir_ / "missing.csv", dir_ / "a.png", ""), IoError);
  EXPECT_FALSE(fs::exists(dir_ / "a.png"));
}

}  // namespace
}  // namespace lamina
