#include "lamina/io/damage_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace lamina {
namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();
constexpr std::uint8_t fiber_flags = fiber_tension | fiber_compression;
constexpr std::uint8_t matrix_flags = matrix_cracking | matrix_crushing;
constexpr double mm = 1e3;    // m -> mm
constexpr double mm2 = 1e6;   // m2 -> mm2

// Call f on x and on each of its mirror images across `planes` (every subset of
// the planes once, applied in increasing plane index): the whole plate's copies
// of one modelled particle.
template <class F>
void for_each_image(const Vec3& x, const std::vector<MirrorPlane>& planes, F&& f) {
  const std::size_t images = std::size_t{1} << planes.size();
  for (std::size_t mask = 0; mask < images; ++mask) {
    Vec3 y = x;
    for (std::size_t p = 0; p < planes.size(); ++p)
      if (mask & (std::size_t{1} << p)) y = mirror(y, planes[p]);
    f(y);
  }
}

// The x-y bounding box of lattice positions.
struct Box {
  double min_x = infinity, max_x = -infinity;
  double min_y = infinity, max_y = -infinity;

  void add(const Vec3& x) {
    min_x = std::min(min_x, x.x);
    max_x = std::max(max_x, x.x);
    min_y = std::min(min_y, x.y);
    max_y = std::max(max_y, x.y);
  }
  bool empty() const { return max_x < min_x; }
  // (max - min) + dp: the length the particles' cells cover; 0 when empty.
  double extent_x(double dp) const { return empty() ? 0.0 : max_x - min_x + dp; }
  double extent_y(double dp) const { return empty() ? 0.0 : max_y - min_y + dp; }
};

// The whole-plate bounding box of the initial positions of `indices`.
Box whole_plate_box(const ParticleStore& s, const std::vector<std::size_t>& indices,
                    const std::vector<MirrorPlane>& planes) {
  Box box;
  for (std::size_t i : indices)
    for_each_image(s.initial_position[i], planes, [&](const Vec3& x) { box.add(x); });
  return box;
}

// Connected components, with 8-connectivity, of the whole-plate lattice cells of
// the initial positions of `indices` (all in one particle layer of spacing dp).
std::size_t count_components(const ParticleStore& s, const std::vector<std::size_t>& indices,
                             const std::vector<MirrorPlane>& planes, double dp) {
  const Box box = whole_plate_box(s, indices, planes);
  if (box.empty()) return 0;
  const auto cell = [dp](double x, double origin) {
    return static_cast<std::size_t>(std::lround((x - origin) / dp));
  };
  const std::size_t nx = cell(box.max_x, box.min_x) + 1, ny = cell(box.max_y, box.min_y) + 1;
  // 0: empty, 1: damaged, not yet reached, 2: reached.
  std::vector<std::uint8_t> grid(nx * ny, 0);
  for (std::size_t i : indices)
    for_each_image(s.initial_position[i], planes, [&](const Vec3& x) {
      grid[cell(x.y, box.min_y) * nx + cell(x.x, box.min_x)] = 1;
    });
  std::size_t components = 0;
  std::vector<std::pair<std::size_t, std::size_t>> stack;
  for (std::size_t start = 0; start < grid.size(); ++start) {
    if (grid[start] != 1) continue;
    ++components;
    grid[start] = 2;
    stack.assign(1, {start % nx, start / nx});
    while (!stack.empty()) {
      const auto [cx, cy] = stack.back();
      stack.pop_back();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          // Unsigned wrap-around of cx + dx at cx = 0 lands beyond nx and is skipped.
          const std::size_t x = cx + static_cast<std::size_t>(dx);
          const std::size_t y = cy + static_cast<std::size_t>(dy);
          if (x >= nx || y >= ny || grid[y * nx + x] != 1) continue;
          grid[y * nx + x] = 2;
          stack.emplace_back(x, y);
        }
    }
  }
  return components;
}

FaceDamage face_damage(const ParticleStore& s, const std::vector<std::size_t>& face,
                       const std::vector<MirrorPlane>& planes, std::size_t factor, double dp) {
  std::vector<std::size_t> matrix;
  FaceDamage out;
  for (std::size_t i : face) {
    if (s.damage[i] & matrix_flags) matrix.push_back(i);
    if (s.damage[i] & fiber_flags) out.fiber_broken += factor;
  }
  const Box box = whole_plate_box(s, matrix, planes);
  out.matrix_extent_x = box.extent_x(dp);
  out.matrix_extent_y = box.extent_y(dp);
  out.matrix_cracks = count_components(s, matrix, planes, dp);
  return out;
}

void add_modes(ModeCounts& counts, std::uint8_t flags) {
  for (int m = 0; m < damage_mode_count; ++m)
    if (flags & damage_mode_flag(m)) ++counts[static_cast<std::size_t>(m)];
}

ModeCounts scaled(ModeCounts counts, std::size_t factor) {
  for (auto& c : counts) c *= factor;
  return counts;
}

nlohmann::ordered_json mode_json(const ModeCounts& counts, nlohmann::ordered_json j = {}) {
  for (int m = 0; m < damage_mode_count; ++m)
    j[std::string(damage_mode_name(m))] = counts[static_cast<std::size_t>(m)];
  return j;
}

nlohmann::ordered_json face_json(const FaceDamage& f) {
  nlohmann::ordered_json j;
  j["matrix_extent_x_mm"] = f.matrix_extent_x * mm;
  j["matrix_extent_y_mm"] = f.matrix_extent_y * mm;
  j["fiber_broken"] = f.fiber_broken;
  j["matrix_cracks"] = f.matrix_cracks;
  return j;
}

}  // namespace

DamageMetrics measure_damage(const ParticleStore& s, const Model& model) {
  DamageMetrics out;
  const std::size_t n = s.owned();
  const std::vector<MirrorPlane>& planes = model.setup.planes;
  const double dp = model.setup.model.spacing > 0.0 ? model.setup.model.spacing
                    : n > 0                          ? s.spacing[0]
                                                     : 0.0;
  const auto factor = static_cast<std::size_t>(std::lround(model.symmetry_factor));

  // Plies and interfaces of the laminate plan (none for a plain target).
  if (model.laminate) {
    const LaminatePlan& plan = *model.laminate;
    out.per_ply.resize(static_cast<std::size_t>(std::max(plan.plies, 0)));
    for (std::size_t p = 0; p < out.per_ply.size(); ++p) {
      out.per_ply[p].ply = static_cast<int>(p);
      if (model.layup && p < model.layup->angles.size())
        out.per_ply[p].angle = model.layup->angles[p];
    }
    if (!model.layup)
      for (const LaminateLayer& layer : plan.layers) {
        const auto p = static_cast<std::size_t>(layer.ply);
        if (!layer.interlayer && layer.ply >= 0 && p < out.per_ply.size())
          out.per_ply[p].angle = layer.angle;
      }
    for (const LaminateInterface& f : plan.interfaces) {
      InterfaceDamage d;
      d.name = f.name;
      d.z = f.z_nominal;
      out.interfaces.push_back(std::move(d));
    }
  }

  // Modelled counts; the face layers' z; the delaminated interlayer particles.
  ModeCounts counts{};
  std::vector<ModeCounts> ply_counts(out.per_ply.size(), ModeCounts{});
  std::vector<std::vector<std::size_t>> delaminated(out.interfaces.size());
  double top = -infinity, bottom = infinity;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.body[i] == 0) continue;
    top = std::max(top, s.initial_position[i].z);
    bottom = std::min(bottom, s.initial_position[i].z);
    const std::uint8_t flags = s.damage[i];
    if (!flags) continue;
    add_modes(counts, flags);
    const std::int32_t ply = s.ply[i], interface = s.interface[i];
    if (interface < 0 && ply >= 0 && static_cast<std::size_t>(ply) < ply_counts.size())
      add_modes(ply_counts[static_cast<std::size_t>(ply)], flags);
    if (interface >= 0 && static_cast<std::size_t>(interface) < delaminated.size() &&
        (flags & delamination))
      delaminated[static_cast<std::size_t>(interface)].push_back(i);
  }
  out.counts = scaled(counts, factor);
  for (std::size_t p = 0; p < out.per_ply.size(); ++p)
    out.per_ply[p].counts = scaled(ply_counts[p], factor);

  for (std::size_t k = 0; k < out.interfaces.size(); ++k) {
    InterfaceDamage& d = out.interfaces[k];
    d.particles = delaminated[k].size() * factor;
    d.area = static_cast<double>(d.particles) * dp * dp;
    const Box box = whole_plate_box(s, delaminated[k], planes);
    d.extent_x = box.extent_x(dp);
    d.extent_y = box.extent_y(dp);
    // The paper's sections (physics.md 1): the particles next to y = 0 and x = 0.
    std::vector<std::size_t> near_p, near_n;
    for (std::size_t i : delaminated[k]) {
      if (std::abs(s.initial_position[i].y) < dp) near_p.push_back(i);
      if (std::abs(s.initial_position[i].x) < dp) near_n.push_back(i);
    }
    d.p_section = whole_plate_box(s, near_p, planes).extent_x(dp);
    d.n_section = whole_plate_box(s, near_n, planes).extent_y(dp);
  }

  // The face layers: target particles within dp/4 of the top and bottom layer.
  std::vector<std::size_t> front, back;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.body[i] == 0) continue;
    const double z0 = s.initial_position[i].z;
    if (std::abs(z0 - top) < 0.25 * dp) front.push_back(i);
    if (std::abs(z0 - bottom) < 0.25 * dp) back.push_back(i);
  }
  out.front_face = face_damage(s, front, planes, factor, dp);
  out.back_face = face_damage(s, back, planes, factor, dp);

  // The crater: the front face's largest downward displacement, and the extent
  // of the part displaced by more than half of it.
  for (std::size_t i : front)
    out.crater.depth = std::max(out.crater.depth, s.initial_position[i].z - s.position[i].z);
  if (out.crater.depth >= 0.1 * dp) {
    std::vector<std::size_t> sunk;
    for (std::size_t i : front)
      if (s.initial_position[i].z - s.position[i].z > 0.5 * out.crater.depth) sunk.push_back(i);
    const Box box = whole_plate_box(s, sunk, planes);
    out.crater.width_x = box.extent_x(dp);
    out.crater.width_y = box.extent_y(dp);
  }

  // The projectile: mass-weighted velocity and centroid, lowest particle.
  double mass = 0.0, momentum_z = 0.0, moment_z = 0.0, lowest = infinity;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.body[i] != 0) continue;
    mass += s.mass[i];
    momentum_z += s.mass[i] * s.velocity[i].z;
    moment_z += s.mass[i] * s.position[i].z;
    lowest = std::min(lowest, s.position[i].z);
  }
  if (mass > 0.0) {
    out.projectile.residual_velocity = -momentum_z / mass;
    out.projectile.penetration_depth = std::max(0.0, -lowest + 0.5 * dp);
    out.projectile.perforated = moment_z / mass < -model.plate_size[2];
  }
  return out;
}

nlohmann::ordered_json to_json(const DamageMetrics& metrics) {
  nlohmann::ordered_json damage;
  damage["counts"] = mode_json(metrics.counts);

  nlohmann::ordered_json plies = nlohmann::ordered_json::array();
  for (const PlyDamage& p : metrics.per_ply) {
    nlohmann::ordered_json j;
    j["ply"] = p.ply;
    j["angle"] = p.angle;
    plies.push_back(mode_json(p.counts, std::move(j)));
  }
  damage["counts_per_ply"] = std::move(plies);

  nlohmann::ordered_json interfaces = nlohmann::ordered_json::array();
  for (const InterfaceDamage& d : metrics.interfaces) {
    nlohmann::ordered_json j;
    j["name"] = d.name;
    j["z_mm"] = d.z * mm;
    j["area_mm2"] = d.area * mm2;
    j["extent_x_mm"] = d.extent_x * mm;
    j["extent_y_mm"] = d.extent_y * mm;
    j["particles"] = d.particles;
    interfaces.push_back(std::move(j));
  }
  damage["interfaces"] = std::move(interfaces);

  // Delaminated length in the P- and N-sections, summed over the interfaces.
  nlohmann::ordered_json sections, per_interface = nlohmann::ordered_json::array();
  double p_total = 0.0, n_total = 0.0;
  for (const InterfaceDamage& d : metrics.interfaces) {
    p_total += d.p_section * mm;
    n_total += d.n_section * mm;
    nlohmann::ordered_json j;
    j["name"] = d.name;
    j["p_delamination_mm"] = d.p_section * mm;
    j["n_delamination_mm"] = d.n_section * mm;
    per_interface.push_back(std::move(j));
  }
  sections["p_delamination_mm"] = p_total;
  sections["n_delamination_mm"] = n_total;
  sections["interfaces"] = std::move(per_interface);

  damage["front_face"] = face_json(metrics.front_face);
  damage["back_face"] = face_json(metrics.back_face);

  nlohmann::ordered_json crater;
  crater["depth_mm"] = metrics.crater.depth * mm;
  crater["width_mm"] = metrics.crater.width_x * mm;
  crater["width_y_mm"] = metrics.crater.width_y * mm;
  damage["crater"] = std::move(crater);
  damage["sections"] = std::move(sections);

  nlohmann::ordered_json projectile;
  projectile["residual_velocity"] = metrics.projectile.residual_velocity;
  projectile["penetration_depth_mm"] = metrics.projectile.penetration_depth * mm;
  projectile["perforated"] = metrics.projectile.perforated;

  nlohmann::ordered_json out;
  out["damage"] = std::move(damage);
  out["projectile_extra"] = std::move(projectile);
  return out;
}

}  // namespace lamina
