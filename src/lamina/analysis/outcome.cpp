#include "lamina/analysis/outcome.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lamina {

ProjectileMotion projectile_motion(const ParticleStore& s) { return projectile_motion(s, {}); }

ProjectileMotion projectile_motion(const ParticleStore& s, const Communicator& comm) {
  ProjectileMotion m;
  m.top_z = -std::numeric_limits<double>::infinity();
  m.bottom_z = std::numeric_limits<double>::infinity();
  Vec3 moment{}, momentum{};
  for (std::size_t i = 0; i < s.owned(); ++i) {
    if (s.body[i] != 0) continue;
    const double mass = s.mass[i];
    m.mass += mass;
    moment += mass * s.position[i];
    momentum += mass * s.velocity[i];
    m.top_z = std::max(m.top_z, s.position[i].z);
    m.bottom_z = std::min(m.bottom_z, s.position[i].z);
  }
  if (comm.distributed()) {
    double sums[] = {m.mass, moment.x, moment.y, moment.z, momentum.x, momentum.y, momentum.z};
    comm.sum(sums);
    m.mass = sums[0];
    moment = {sums[1], sums[2], sums[3]};
    momentum = {sums[4], sums[5], sums[6]};
    m.top_z = comm.max(m.top_z);
    m.bottom_z = comm.min(m.bottom_z);
  }
  if (m.mass > 0.0) {
    // Divided, not multiplied by 1 / mass: the summary's residual velocity
    // and perforation (damage_metrics) read these and kept their digits.
    m.centroid = {moment.x / m.mass, moment.y / m.mass, moment.z / m.mass};
    m.velocity = {momentum.x / m.mass, momentum.y / m.mass, momentum.z / m.mass};
  } else {
    m.top_z = m.bottom_z = 0.0;
  }
  return m;
}

std::string to_string(Outcome o) {
  switch (o) {
    case Outcome::perforated:
      return "perforated";
    case Outcome::rebounded:
      return "rebounded";
    case Outcome::stopped:
      return "stopped";
    case Outcome::undecided:
      break;
  }
  return "undecided";
}

OutcomeJudge::OutcomeJudge(double impact_speed, double back_face_z, double length,
                           double contact_time, OutcomeRules rules)
    : speed_(impact_speed),
      back_face_z_(back_face_z),
      length_(length),
      contact_time_(contact_time),
      rules_(rules),
      decided_at_(std::numeric_limits<double>::quiet_NaN()) {}

Outcome OutcomeJudge::sample(double t, const ProjectileMotion& motion) {
  if (outcome_ != Outcome::undecided || motion.mass <= 0.0) return outcome_;
  const double vz = motion.velocity.z;
  if (!samples_.empty() && !(t > samples_.back().first)) return outcome_;
  samples_.emplace_back(t, vz);
  // Nothing is decided before the projectile reaches the plate, nor on the
  // first sample.
  if (samples_.size() < 2 || t < contact_time_) return outcome_;

  if (vz > rules_.rebound_share * speed_) {
    outcome_ = Outcome::rebounded;
  } else if (-vz <= rules_.rest_share * speed_) {
    outcome_ = Outcome::stopped;
  } else {
    const double travel_time = length_ / -vz;
    const double window = rules_.window_share * travel_time;
    // Keep the samples of the last window and the one just before it, which
    // the window's rate starts from.
    while (samples_.size() > 2 && samples_[1].first <= t - window) samples_.pop_front();
    const auto [t0, vz0] = samples_.front();
    // Wholly past the back face and moving on: perforated once the speed is
    // steady, i.e. it changes by less than steady_share of itself over the
    // time the projectile takes to travel its own length, the rate taken
    // over a whole window.
    if (motion.top_z < back_face_z_ && t - t0 >= window) {
      const double rate = (vz - vz0) / (t - t0);
      if (std::abs(rate) * travel_time < rules_.steady_share * -vz) outcome_ = Outcome::perforated;
    }
  }
  if (outcome_ != Outcome::undecided) decided_at_ = t;
  return outcome_;
}

}  // namespace lamina
