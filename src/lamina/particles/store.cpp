#include "lamina/particles/store.hpp"

#include <cassert>

namespace lamina {
namespace {

// Apply `f(vector)` to every field that exists for all particles, owned and ghost.
template <class Store, class F>
void for_each_hot(Store& s, F&& f) {
  f(s.position);
  f(s.velocity);
  f(s.mass);
  f(s.density);
  f(s.smoothing);
  f(s.spacing);
  f(s.sound_speed);
  f(s.wave_axis);
  f(s.pressure);
  f(s.stress);
  f(s.artificial_stress);
  f(s.material);
  f(s.body);
  f(s.laminate_tag);
}
template <class Store, class F>
void for_each_owned_only(Store& s, F&& f) {
  f(s.acceleration);
  f(s.internal_energy);
  f(s.energy_rate);
  f(s.density_rate);
  f(s.velocity_gradient);
  f(s.material_stress);
  f(s.material_axes);
  f(s.held);
  f(s.id);
  f(s.initial_position);
  f(s.ply);
  f(s.interface);
  f(s.ply_angle);
  f(s.damage);
  f(s.damage_time);
  f(s.shear_share);
  f(s.shear_strain);
}

// Mirror a stress across a plane normal to `axis`: the reflection R = I - 2 n n
// gives R s R, which negates exactly the shear components with one index on the axis.
Sym3 mirror_stress(Sym3 s, int axis) {
  if (axis == 0) {
    s.xy = -s.xy;
    s.xz = -s.xz;
  } else if (axis == 1) {
    s.xy = -s.xy;
    s.yz = -s.yz;
  } else {
    s.xz = -s.xz;
    s.yz = -s.yz;
  }
  return s;
}

}  // namespace

std::size_t ParticleStore::add(const Vec3& x, const Vec3& v, double m, double rho, double h,
                               double dp, std::int32_t mat, std::int32_t b) {
  assert(ghosts() == 0);
  position.push_back(x);
  velocity.push_back(v);
  mass.push_back(m);
  density.push_back(rho);
  smoothing.push_back(h);
  spacing.push_back(dp);
  sound_speed.push_back(0.0);
  wave_axis.push_back({});
  pressure.push_back(0.0);
  stress.push_back({});
  artificial_stress.push_back({});
  material.push_back(mat);
  body.push_back(b);
  laminate_tag.push_back(0);
  acceleration.push_back({});
  internal_energy.push_back(0.0);
  energy_rate.push_back(0.0);
  density_rate.push_back(0.0);
  velocity_gradient.push_back({});
  material_stress.push_back({});
  material_axes.push_back(Mat3::identity());
  ply.push_back(-1);
  interface.push_back(-1);
  ply_angle.push_back(0.0f);
  damage.push_back(0);
  damage_time.push_back({-1.0f, -1.0f, -1.0f, -1.0f, -1.0f});
  shear_share.push_back({0.0f, 0.0f, 0.0f, 0.0f, 0.0f});
  shear_strain.push_back({0.0, 0.0, 0.0, 0.0});
  held.push_back(0);
  id.push_back(static_cast<std::uint32_t>(owned_));
  initial_position.push_back(x);
  return owned_++;
}

void ParticleStore::clear_ghosts() {
  for_each_hot(*this, [&](auto& v) { v.resize(owned_); });
  ghost_link.clear();
}

void ParticleStore::add_ghosts(const GhostLink* links, std::size_t count,
                               const std::vector<MirrorPlane>& planes) {
  const std::size_t first = size();
  // resize() fills the new entries once; refresh_ghost then writes every hot
  // field of each, in parallel (one push_back copy at a time was serial).
  for_each_hot(*this, [&](auto& v) { v.resize(first + count); });
  ghost_link.insert(ghost_link.end(), links, links + count);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < count; ++k) refresh_ghost(first + k, planes);
}

void ParticleStore::refresh_ghost(std::size_t g, const std::vector<MirrorPlane>& planes) {
  const GhostLink link = ghost_link[g - owned_];
  const std::size_t s = link.source;
  Vec3 x = position[s], v = velocity[s], a = wave_axis[s];
  Sym3 sig = stress[s], r = artificial_stress[s];
  for (std::size_t p = 0; p < planes.size(); ++p) {
    if (!(link.planes & (1u << p))) continue;
    const int axis = planes[p].axis;
    x = mirror(x, planes[p]);
    v[axis] = -v[axis];
    a[axis] = -a[axis];
    sig = mirror_stress(sig, axis);
    r = mirror_stress(r, axis);
  }
  position[g] = x;
  velocity[g] = v;
  stress[g] = sig;
  artificial_stress[g] = r;
  mass[g] = mass[s];
  density[g] = density[s];
  smoothing[g] = smoothing[s];
  spacing[g] = spacing[s];
  sound_speed[g] = sound_speed[s];
  wave_axis[g] = a;
  pressure[g] = pressure[s];
  material[g] = material[s];
  body[g] = body[s];
  laminate_tag[g] = laminate_tag[s];
}

void ParticleStore::refresh_ghosts(const std::vector<MirrorPlane>& planes) {
  const std::size_t n = ghosts();
  // Chunks taken as threads come free: with static halves, the thread with
  // the first plane's ghosts took about three times as long as the other on
  // the paper case (perf samples 80 against 28).
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t k = 0; k < n; ++k) refresh_ghost(owned_ + k, planes);
}

void ParticleStore::shrink_to_fit() {
  auto shrink = [](auto& v) { v.shrink_to_fit(); };
  for_each_hot(*this, shrink);
  for_each_owned_only(*this, shrink);
  ghost_link.shrink_to_fit();
}

void ParticleStore::reserve(std::size_t count) {
  auto room = [&](auto& v) { v.reserve(count); };
  for_each_hot(*this, room);
  for_each_owned_only(*this, room);
}

void ParticleStore::reserve_ghosts(std::size_t count) {
  for_each_hot(*this, [&](auto& v) { v.reserve(owned_ + count); });
  ghost_link.reserve(count);
}

std::size_t ParticleStore::bytes() const {
  std::size_t b = 0;
  auto add_bytes = [&](const auto& v) { b += v.capacity() * sizeof(v[0]); };
  for_each_hot(*this, add_bytes);
  for_each_owned_only(*this, add_bytes);
  b += ghost_link.capacity() * sizeof(GhostLink);
  return b;
}

}  // namespace lamina
