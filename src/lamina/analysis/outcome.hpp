#pragma once
/// What the projectile's motion says about how an impact ends
/// (docs/outputs.md, "The outcome"): it has passed the back face and flies
/// on at a steady speed (perforated), it has turned back (rebounded), or it
/// no longer moves into the plate (stopped). A ballistic study
/// (run/ballistic) needs each member run until its outcome is decided, not
/// to a fixed end time: at 4 us a 217 m/s ball can still be moving into the
/// plate at 20 m/s, which is no residual velocity.
#include <deque>
#include <string>
#include <utility>

#include "lamina/core/tensor.hpp"
#include "lamina/parallel/communicator.hpp"
#include "lamina/particles/store.hpp"

namespace lamina {

/// The projectile (body 0) as a whole at one moment, from its owned particles.
/// A mirror plane's images share every quantity here except the components
/// normal to the plane, which the images cancel; the outcome reads z only,
/// which no mirror plane (x = 0 or y = 0) reverses.
struct ProjectileMotion {
  double mass = 0.0;      ///< kg, of the modelled particles
  Vec3 centroid{};        ///< m, mass-weighted mean position
  Vec3 velocity{};        ///< m/s, mass-weighted mean velocity
  double top_z = 0.0;     ///< m, the highest particle centre
  double bottom_z = 0.0;  ///< m, the lowest particle centre
};

/// The projectile's motion in `store` (owned particles of body 0); mass 0
/// when the model has no projectile particle.
ProjectileMotion projectile_motion(const ParticleStore& store);
/// The same over the owned particles of every rank of `comm` (alone: the same
/// sums in the same order as the one above).
ProjectileMotion projectile_motion(const ParticleStore& store, const Communicator& comm);

enum class Outcome { undecided, perforated, rebounded, stopped };
std::string to_string(Outcome o);

/// The thresholds of the decision, each a share of the impact speed or a
/// length of the projectile (docs/outputs.md, "The outcome", gives the reasons).
struct OutcomeRules {
  /// Stopped or turned back: the speed into the plate (-v_z) has fallen to
  /// this share of the impact speed or below. 1 %: a ball lodged in a plate
  /// moves with the plate's vibration, a few per cent of the impact speed at
  /// most, and the rule waits for the plate's motion to turn.
  double rest_share = 0.01;
  /// Turned back rather than stopped: moving away from the plate (+v_z) at
  /// more than this share of the impact speed.
  double rebound_share = 0.01;
  /// Perforated: the velocity would change by less than this share of itself
  /// while the projectile travels one of its own lengths (debris that still
  /// pushes or drags it changes it faster). 2 %: the residual velocity is
  /// then known to about 2 %, as a pair of light screens a few calibres
  /// behind a target would measure it.
  double steady_share = 0.02;
  /// The rate of change is taken over this share of that travel time, not
  /// between two samples: the speed of a projectile that drags debris
  /// fluctuates from sample to sample while it falls.
  double window_share = 0.25;
};

/// Decides the outcome from the projectile's motion sampled over time. The
/// first sample only records; each later one can decide (after first
/// contact), and once decided the outcome stays.
class OutcomeJudge {
 public:
  /// `impact_speed` m/s (> 0), `back_face_z` m (the plate's bottom face; the
  /// projectile has passed it when its highest particle is below it; +inf
  /// or NaN: a target that cannot be perforated), `length` m (the
  /// projectile's length along z, its diameter for a sphere), `contact_time`
  /// s (nothing is decided before it).
  OutcomeJudge(double impact_speed, double back_face_z, double length, double contact_time,
               OutcomeRules rules = {});

  /// Take the sample at time `t` (s, later than the last one); returns the
  /// outcome, undecided until one is reached.
  Outcome sample(double t, const ProjectileMotion& motion);

  Outcome outcome() const { return outcome_; }
  /// s, the time of the sample that decided it (NaN while undecided).
  double decided_at() const { return decided_at_; }

 private:
  double speed_, back_face_z_, length_, contact_time_;
  OutcomeRules rules_;
  std::deque<std::pair<double, double>> samples_;  ///< (t, v_z), over the last window
  Outcome outcome_ = Outcome::undecided;
  double decided_at_;
};

}  // namespace lamina
