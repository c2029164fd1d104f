#include "lamina/particles/store.hpp"

#include <cassert>
#include <stdexcept>

namespace lamina {
std::size_t ParticleStore::add(const Vec3& x, const Vec3& v, double m, double rho, double h,
                               double dp, std::int32_t mat, std::int32_t b) {
  assert(ghosts() == 0);
  for_each_particle_field<added_fields>(
      [&](const auto& f) { (this->*f.member).push_back(f.initial); });
  position.back() = x;
  velocity.back() = v;
  mass.back() = m;
  density.back() = rho;
  smoothing.back() = h;
  spacing.back() = dp;
  material.back() = mat;
  body.back() = b;
  id.back() = static_cast<std::uint32_t>(owned_);
  initial_position.back() = x;
  return owned_++;
}

void ParticleStore::clear_ghosts() {
  for_each_particle_field<ghost_fields>([&](const auto& f) { (this->*f.member).resize(owned_); });
  ghost_link.clear();
  ghost_runs_.clear();
}

void ParticleStore::add_ghosts(const GhostLink* links, std::size_t count,
                               const std::vector<MirrorPlane>& planes) {
  const std::size_t first = size();
  // resize() fills the new entries once; refresh_ghost then writes every hot
  // field of each, in parallel (one push_back copy at a time was serial).
  for_each_particle_field<ghost_fields>(
      [&](const auto& f) { (this->*f.member).resize(first + count); });
  ghost_link.insert(ghost_link.end(), links, links + count);
  if (!ghost_runs_.empty() && ghost_runs_.back().kind == GhostSource::mirror)
    ghost_runs_.back().count += count;
  else
    ghost_runs_.push_back({.kind = GhostSource::mirror, .first = first - owned_, .count = count});
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < count; ++k) refresh_ghost(first + k, planes);
}

void ParticleStore::add_remote_ghosts(std::size_t count) {
  const std::size_t first = size();
  for_each_particle_field<ghost_fields>(
      [&](const auto& f) { (this->*f.member).resize(first + count); });
  ghost_link.insert(ghost_link.end(), count, GhostLink{.source = remote_source, .planes = 0});
  if (!ghost_runs_.empty() && ghost_runs_.back().kind == GhostSource::remote)
    ghost_runs_.back().count += count;
  else
    ghost_runs_.push_back({.kind = GhostSource::remote, .first = first - owned_, .count = count});
}

std::size_t ParticleStore::remote_ghosts_begin() const {
  std::size_t first = size();
  for (const GhostRun& run : ghost_runs_) {
    if (run.kind == GhostSource::remote) {
      if (first == size()) first = owned_ + run.first;
    } else if (first != size() && run.count > 0) {
      throw std::logic_error("ParticleStore: a mirror ghost follows the remote ghosts");
    }
  }
  return first;
}

void ParticleStore::set_owned_after_migration(std::size_t count) {
  assert(ghost_link.empty());
  owned_ = count;
  ghost_link.clear();
  ghost_runs_.clear();
}

void ParticleStore::refresh_ghost(std::size_t g, const std::vector<MirrorPlane>& planes) {
  const GhostLink link = ghost_link[g - owned_];
  const std::size_t s = link.source;
  const MirrorImage image(planes, link.planes);
  for_each_particle_field<refreshed_fields>([&](const auto& f) {
    auto& values = this->*f.member;
    if constexpr (std::is_same_v<typename std::decay_t<decltype(f)>::value_type, Vec3>) {
      values[g] = f.flags.ghost == GhostCopy::point ? image.point(values[s]) : image(values[s]);
    } else {
      values[g] = image(values[s]);
    }
  });
}

void ParticleStore::refresh_ghosts(const std::vector<MirrorPlane>& planes) {
  for (const GhostRun& run : ghost_runs_) {
    switch (run.kind) {
      case GhostSource::mirror: {
        const std::size_t first = owned_ + run.first;
        // Chunks taken as threads come free: with static halves, the thread
        // with the first plane's ghosts took about three times as long as
        // the other on the paper case (perf samples 80 against 28).
#pragma omp parallel for schedule(dynamic, 256)
        for (std::size_t k = 0; k < run.count; ++k) refresh_ghost(first + k, planes);
        break;
      }
      case GhostSource::remote:
        break;  // the halo exchange's (parallel/domain.hpp)
    }
  }
}

template <class T>
void ParticleStore::copy_to_ghosts(std::vector<T>& values,
                                   const std::vector<MirrorPlane>& planes) const {
  values.resize(size());
  for (const GhostRun& run : ghost_runs_) {
    switch (run.kind) {
      case GhostSource::mirror: {
        const std::size_t first = owned_ + run.first, end = first + run.count;
#pragma omp parallel for schedule(static)
        for (std::size_t g = first; g < end; ++g) {
          const GhostLink link = ghost_link[g - owned_];
          values[g] = MirrorImage(planes, link.planes)(values[link.source]);
        }
        break;
      }
      case GhostSource::remote:
        break;
    }
  }
}
template void ParticleStore::copy_to_ghosts(std::vector<double>&,
                                            const std::vector<MirrorPlane>&) const;
template void ParticleStore::copy_to_ghosts(std::vector<Vec3>&,
                                            const std::vector<MirrorPlane>&) const;
template void ParticleStore::copy_to_ghosts(std::vector<Sym3>&,
                                            const std::vector<MirrorPlane>&) const;
template void ParticleStore::copy_to_ghosts(std::vector<Mat3>&,
                                            const std::vector<MirrorPlane>&) const;
template void ParticleStore::copy_to_ghosts(std::vector<CrackSides>&,
                                            const std::vector<MirrorPlane>&) const;

void ParticleStore::copy_points_to_ghosts(std::vector<Vec3>& points,
                                          const std::vector<MirrorPlane>& planes) const {
  points.resize(size());
  for (const GhostRun& run : ghost_runs_) {
    if (run.kind != GhostSource::mirror) continue;  // remote: the halo's
    const std::size_t first = owned_ + run.first, end = first + run.count;
#pragma omp parallel for schedule(static)
    for (std::size_t g = first; g < end; ++g) {
      const GhostLink link = ghost_link[g - owned_];
      points[g] = MirrorImage(planes, link.planes).point(points[link.source]);
    }
  }
}

void ParticleStore::shrink_to_fit() {
  for_each_particle_field([&](const auto& f) { (this->*f.member).shrink_to_fit(); });
  ghost_link.shrink_to_fit();
}

void ParticleStore::reserve(std::size_t count) {
  for_each_particle_field<added_fields>([&](const auto& f) { (this->*f.member).reserve(count); });
}

void ParticleStore::reserve_ghosts(std::size_t count) {
  for_each_particle_field<ghost_fields>(
      [&](const auto& f) { (this->*f.member).reserve(owned_ + count); });
  ghost_link.reserve(count);
}

std::size_t ParticleStore::bytes() const {
  std::size_t b = 0;
  for_each_particle_field([&](const auto& f) {
    const auto& v = this->*f.member;
    b += v.capacity() * sizeof(v[0]);
  });
  b += ghost_link.capacity() * sizeof(GhostLink);
  b += ghost_runs_.capacity() * sizeof(GhostRun);
  return b;
}

}  // namespace lamina
