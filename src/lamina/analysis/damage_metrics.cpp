#include "lamina/analysis/damage_metrics.hpp"

#include "lamina/analysis/outcome.hpp"
#include "lamina/io/json_path.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>

namespace lamina {
namespace {

constexpr double infinity = std::numeric_limits<double>::infinity();
constexpr std::uint8_t fiber_flags = fiber_tension | fiber_compression;
constexpr std::uint8_t matrix_flags = matrix_cracking | matrix_crushing;
constexpr double mm_per_m = 1e3;
constexpr double mm2 = 1e6;  // m2 -> mm2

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
// the initial positions of `indices` (all in one particle layer of spacing dp),
// with their shapes (header comment), largest first.
std::vector<DamageComponent> find_components(const ParticleStore& s,
                                             const std::vector<std::size_t>& indices,
                                             const std::vector<MirrorPlane>& planes, double dp) {
  const Box box = whole_plate_box(s, indices, planes);
  if (box.empty()) return {};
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
  std::vector<DamageComponent> out;
  std::vector<std::pair<std::size_t, std::size_t>> stack, members;
  for (std::size_t start = 0; start < grid.size(); ++start) {
    if (grid[start] != 1) continue;
    grid[start] = 2;
    stack.assign(1, {start % nx, start / nx});
    members.clear();
    while (!stack.empty()) {
      const auto [cx, cy] = stack.back();
      stack.pop_back();
      members.emplace_back(cx, cy);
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
    // Moments in cell units (integers, exact), so a straight row has an exactly
    // zero cross moment and angle 0.
    const auto n = static_cast<double>(members.size());
    double mx = 0.0, my = 0.0;
    for (const auto& [cx, cy] : members) {
      mx += static_cast<double>(cx);
      my += static_cast<double>(cy);
    }
    mx /= n;
    my /= n;
    double sxx = 0.0, syy = 0.0, sxy = 0.0;
    for (const auto& [cx, cy] : members) {
      const double u = static_cast<double>(cx) - mx, v = static_cast<double>(cy) - my;
      sxx += u * u;
      syy += v * v;
      sxy += u * v;
    }
    // The major axis of the second-moment tensor: tan(2 theta) = 2 Sxy / (Sxx - Syy).
    double theta = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    if (theta <= -0.5 * std::numbers::pi) theta += std::numbers::pi;  // keep (-90, 90]
    const double c = std::cos(theta), sn = std::sin(theta);
    double a_min = infinity, a_max = -infinity, b_min = infinity, b_max = -infinity;
    double i_min = infinity, i_max = -infinity, j_min = infinity, j_max = -infinity;
    double nearest = infinity;
    for (const auto& [cx, cy] : members) {
      const double u = static_cast<double>(cx) - mx, v = static_cast<double>(cy) - my;
      const double a = u * c + v * sn, b = -u * sn + v * c;
      a_min = std::min(a_min, a);
      a_max = std::max(a_max, a);
      b_min = std::min(b_min, b);
      b_max = std::max(b_max, b);
      i_min = std::min(i_min, static_cast<double>(cx));
      i_max = std::max(i_max, static_cast<double>(cx));
      j_min = std::min(j_min, static_cast<double>(cy));
      j_max = std::max(j_max, static_cast<double>(cy));
      const double x = box.min_x + static_cast<double>(cx) * dp;
      const double y = box.min_y + static_cast<double>(cy) * dp;
      nearest = std::min(nearest, std::hypot(x, y));
    }
    DamageComponent k;
    k.cells = members.size();
    k.area = n * dp * dp;
    k.centroid_x = box.min_x + mx * dp;
    k.centroid_y = box.min_y + my * dp;
    k.angle = theta * 180.0 / std::numbers::pi;
    k.length = (a_max - a_min + 1.0) * dp;
    k.width = (b_max - b_min + 1.0) * dp;
    k.extent_x = (i_max - i_min + 1.0) * dp;
    k.extent_y = (j_max - j_min + 1.0) * dp;
    k.distance = nearest;
    out.push_back(k);
  }
  std::sort(out.begin(), out.end(), [](const DamageComponent& a, const DamageComponent& b) {
    if (a.cells != b.cells) return a.cells > b.cells;
    if (a.centroid_x != b.centroid_x) return a.centroid_x < b.centroid_x;
    return a.centroid_y < b.centroid_y;
  });
  return out;
}

FaceDamage face_damage(const ParticleStore& s, const std::vector<std::size_t>& face,
                       const std::vector<MirrorPlane>& planes, std::size_t factor, double dp) {
  std::vector<std::size_t> matrix, fibre;
  FaceDamage out;
  for (std::size_t i : face) {
    if (s.damage[i] & matrix_flags) matrix.push_back(i);
    if (s.damage[i] & fiber_flags) fibre.push_back(i);
  }
  out.fiber_broken = fibre.size() * factor;
  const Box box = whole_plate_box(s, matrix, planes);
  out.matrix_extent_x = box.extent_x(dp);
  out.matrix_extent_y = box.extent_y(dp);
  out.matrix_components = find_components(s, matrix, planes, dp);
  out.fiber_components = find_components(s, fibre, planes, dp);
  out.matrix_cracks = out.matrix_components.size();
  out.matrix_cracks_with_axis = static_cast<std::size_t>(
      std::count_if(out.matrix_components.begin(), out.matrix_components.end(),
                    [](const DamageComponent& k) { return k.cells >= crack_min_cells; }));
  return out;
}

// dp x the number of distinct lattice columns (along x when `along_x`, else
// along y) of the whole-plate images of `indices` that lie next to the section
// plane (|y| < dp for along_x, |x| < dp otherwise).
double section_length(const ParticleStore& s, const std::vector<std::size_t>& indices,
                      const std::vector<MirrorPlane>& planes, double dp, bool along_x) {
  std::vector<long> columns;
  for (std::size_t i : indices)
    for_each_image(s.initial_position[i], planes, [&](const Vec3& x) {
      if (std::abs(along_x ? x.y : x.x) < dp)
        columns.push_back(std::lround(std::floor((along_x ? x.x : x.y) / dp)));
    });
  std::sort(columns.begin(), columns.end());
  columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  return static_cast<double>(columns.size()) * dp;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  const double upper = v[m];
  if (v.size() % 2) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m));
  return 0.5 * (lower + upper);
}

nlohmann::ordered_json component_json(const DamageComponent& k) {
  nlohmann::ordered_json j;
  j["cells"] = k.cells;
  j["area_mm2"] = k.area * mm2;
  j["centroid_x_mm"] = k.centroid_x * mm_per_m;
  j["centroid_y_mm"] = k.centroid_y * mm_per_m;
  j["angle_deg"] = k.angle;
  j["length_mm"] = k.length * mm_per_m;
  j["width_mm"] = k.width * mm_per_m;
  j["extent_x_mm"] = k.extent_x * mm_per_m;
  j["extent_y_mm"] = k.extent_y * mm_per_m;
  j["distance_mm"] = k.distance * mm_per_m;
  return j;
}

nlohmann::ordered_json components_json(const std::vector<DamageComponent>& list) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const DamageComponent& k : list) j.push_back(component_json(k));
  return j;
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
  j["matrix_extent_x_mm"] = f.matrix_extent_x * mm_per_m;
  j["matrix_extent_y_mm"] = f.matrix_extent_y * mm_per_m;
  j["fiber_broken"] = f.fiber_broken;
  j["matrix_cracks"] = f.matrix_cracks;
  j["matrix_cracks_with_axis"] = f.matrix_cracks_with_axis;
  j["matrix_components"] = components_json(f.matrix_components);
  j["fiber_components"] = components_json(f.fiber_components);
  return j;
}

// The projectile's residual velocity vector, exit angle and angular velocity
// (ProjectileMetrics) from its particles and their mirror images.
void measure_motion(const ParticleStore& s, const std::vector<MirrorPlane>& planes,
                    ProjectileMetrics& out) {
  const std::size_t n = s.owned();
  // A velocity's image: a mirror plane through the origin or not, the
  // velocity's normal component changes sign (offset 0 for a vector).
  std::vector<MirrorPlane> through_origin = planes;
  for (MirrorPlane& p : through_origin) p.offset = 0.0;
  double mass = 0.0;
  Vec3 momentum{}, moment{};
  for (std::size_t i = 0; i < n; ++i) {
    if (s.body[i] != 0) continue;
    mass += s.mass[i];
    momentum += s.mass[i] * s.velocity[i];
    moment += s.mass[i] * s.position[i];
  }
  Vec3 v = (1.0 / mass) * momentum, c = (1.0 / mass) * moment;
  for (const MirrorPlane& p : planes) {
    v[p.axis] = 0.0;       // the images' components cancel
    c[p.axis] = p.offset;  // the whole body's centre lies on the plane
  }
  out.residual_velocity_vector = v;
  const double lateral = std::hypot(v.x, v.y), speed = norm(v);
  out.exit_angle =
      speed > 0.0 ? std::atan2(lateral, std::abs(v.z)) * 180.0 / std::numbers::pi : 0.0;

  // L and I of the whole projectile about c; the velocity relative to the
  // mean, so that round-off in the mean motion does not leak into L.
  Vec3 angular{};
  Mat3 inertia{};
  for (std::size_t i = 0; i < n; ++i) {
    if (s.body[i] != 0) continue;
    const double m = s.mass[i];
    const std::size_t images = std::size_t{1} << planes.size();
    for (std::size_t mask = 0; mask < images; ++mask) {
      Vec3 x = s.position[i], u = s.velocity[i];
      for (std::size_t p = 0; p < planes.size(); ++p)
        if (mask & (std::size_t{1} << p)) {
          x = mirror(x, planes[p]);
          u = mirror(u, through_origin[p]);
        }
      const Vec3 r = x - c, w = u - v;
      angular += m * cross(r, w);
      const double r2 = dot(r, r);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) inertia(a, b) += m * ((a == b ? r2 : 0.0) - r[a] * r[b]);
    }
  }
  const double det = determinant(inertia);
  Vec3 omega = det > 0.0 ? inverse(inertia, det) * angular : Vec3{};
  // A mirror plane keeps only the pseudovector's component normal to it.
  std::array<bool, 3> keep{true, true, true};
  for (const MirrorPlane& p : planes)
    for (int a = 0; a < 3; ++a)
      if (a != p.axis) keep[static_cast<std::size_t>(a)] = false;
  for (int a = 0; a < 3; ++a)
    if (!keep[static_cast<std::size_t>(a)]) omega[a] = 0.0;
  out.angular_velocity = omega;
}

}  // namespace

DamageMetrics measure_damage(const ParticleStore& s, const Model& model, double contact_time) {
  DamageMetrics out;
  out.contact_time = contact_time;
  const std::size_t n = s.owned();
  const std::vector<MirrorPlane>& planes = model.setup.planes;
  const double dp = model.setup.model.spacing > 0.0 ? model.setup.model.spacing
                    : n > 0                         ? s.spacing[0]
                                                    : 0.0;
  const auto factor = static_cast<std::size_t>(std::lround(model.symmetry_factor));
  out.spacing = dp;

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
  std::array<std::vector<double>, damage_mode_count> shares;
  double top = -infinity, bottom = infinity;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.body[i] == 0) continue;
    top = std::max(top, s.initial_position[i].z);
    bottom = std::min(bottom, s.initial_position[i].z);
    const std::uint8_t flags = s.damage[i];
    if (!flags) continue;
    add_modes(counts, flags);
    for (int m = 0; m < damage_mode_count; ++m)
      if (flags & damage_mode_flag(m))
        shares[static_cast<std::size_t>(m)].push_back(
            s.shear_share[i][static_cast<std::size_t>(m)]);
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
  for (std::size_t m = 0; m < shares.size(); ++m) out.shear_share_median[m] = median(shares[m]);

  for (std::size_t k = 0; k < out.interfaces.size(); ++k) {
    InterfaceDamage& d = out.interfaces[k];
    d.particles = delaminated[k].size() * factor;
    d.area = static_cast<double>(d.particles) * dp * dp;
    const Box box = whole_plate_box(s, delaminated[k], planes);
    d.extent_x = box.extent_x(dp);
    d.extent_y = box.extent_y(dp);
    // The paper's sections (docs/physics.md 1): the particles next to y = 0 and x = 0.
    std::vector<std::size_t> near_p, near_n;
    for (std::size_t i : delaminated[k]) {
      if (std::abs(s.initial_position[i].y) < dp) near_p.push_back(i);
      if (std::abs(s.initial_position[i].x) < dp) near_n.push_back(i);
    }
    d.p_section = whole_plate_box(s, near_p, planes).extent_x(dp);
    d.n_section = whole_plate_box(s, near_n, planes).extent_y(dp);
    d.p_length = section_length(s, delaminated[k], planes, dp, true);
    d.n_length = section_length(s, delaminated[k], planes, dp, false);
    d.components = find_components(s, delaminated[k], planes, dp);
    constexpr auto delamination_index = static_cast<std::size_t>(damage_mode_count - 1);
    for (std::size_t i : delaminated[k]) {
      const double t = s.damage_time[i][delamination_index];
      if (t >= 0.0 && !(t >= d.onset_time)) d.onset_time = t;  // NaN at first
    }
    d.onset_after_contact = d.onset_time - contact_time;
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
  const ProjectileMotion motion = projectile_motion(s);
  if (motion.mass > 0.0) {
    out.projectile.residual_velocity = -motion.velocity.z;
    out.projectile.penetration_depth = std::max(0.0, -motion.bottom_z + 0.5 * dp);
    out.projectile.perforated = motion.centroid.z < -model.plate_size[2];
    measure_motion(s, planes, out.projectile);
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
    j["z_mm"] = d.z * mm_per_m;
    j["area_mm2"] = d.area * mm2;
    j["extent_x_mm"] = d.extent_x * mm_per_m;
    j["extent_y_mm"] = d.extent_y * mm_per_m;
    j["particles"] = d.particles;
    j["onset_time_s"] = number_or_null(d.onset_time);
    j["onset_after_contact_s"] = number_or_null(d.onset_after_contact);
    j["patches"] = d.components.size();
    j["largest_patch"] = d.components.empty() ? nlohmann::ordered_json(nullptr)
                                              : component_json(d.components.front());
    j["components"] = components_json(d.components);
    interfaces.push_back(std::move(j));
  }
  damage["interfaces"] = std::move(interfaces);

  // Delaminated length in the P- and N-sections, summed over the interfaces.
  nlohmann::ordered_json sections, per_interface = nlohmann::ordered_json::array();
  double p_total = 0.0, n_total = 0.0, p_cells = 0.0, n_cells = 0.0;
  for (const InterfaceDamage& d : metrics.interfaces) {
    p_total += d.p_section * mm_per_m;
    n_total += d.n_section * mm_per_m;
    p_cells += d.p_length * mm_per_m;
    n_cells += d.n_length * mm_per_m;
    nlohmann::ordered_json j;
    j["name"] = d.name;
    j["p_delamination_mm"] = d.p_section * mm_per_m;
    j["n_delamination_mm"] = d.n_section * mm_per_m;
    j["p_length_mm"] = d.p_length * mm_per_m;
    j["n_length_mm"] = d.n_length * mm_per_m;
    per_interface.push_back(std::move(j));
  }
  sections["p_delamination_mm"] = p_total;
  sections["n_delamination_mm"] = n_total;
  sections["interfaces"] = std::move(per_interface);
  sections["p_length_mm"] = p_cells;
  sections["n_length_mm"] = n_cells;

  damage["front_face"] = face_json(metrics.front_face);
  damage["back_face"] = face_json(metrics.back_face);

  nlohmann::ordered_json crater;
  crater["depth_mm"] = metrics.crater.depth * mm_per_m;
  crater["width_mm"] = metrics.crater.width_x * mm_per_m;
  crater["width_y_mm"] = metrics.crater.width_y * mm_per_m;
  damage["crater"] = std::move(crater);
  damage["sections"] = std::move(sections);
  nlohmann::ordered_json shear;
  for (int m = 0; m < damage_mode_count; ++m)
    shear[std::string(damage_mode_name(m))] =
        number_or_null(metrics.shear_share_median[static_cast<std::size_t>(m)]);
  damage["shear_share_at_onset"] = std::move(shear);
  damage["spacing_mm"] = metrics.spacing * mm_per_m;
  damage["contact_time_s"] = number_or_null(metrics.contact_time);

  nlohmann::ordered_json projectile;
  projectile["residual_velocity"] = metrics.projectile.residual_velocity;
  projectile["penetration_depth_mm"] = metrics.projectile.penetration_depth * mm_per_m;
  projectile["perforated"] = metrics.projectile.perforated;
  const Vec3& v = metrics.projectile.residual_velocity_vector;
  projectile["residual_velocity_vector_m_s"] = {v.x, v.y, v.z};
  projectile["exit_angle_deg"] = metrics.projectile.exit_angle;
  const Vec3& w = metrics.projectile.angular_velocity;
  projectile["angular_velocity_rad_s"] = {w.x, w.y, w.z};

  nlohmann::ordered_json out;
  out["damage"] = std::move(damage);
  out["projectile_extra"] = std::move(projectile);
  return out;
}

}  // namespace lamina
