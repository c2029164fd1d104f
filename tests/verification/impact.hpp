#pragma once
// Test fixture: a small ball-on-plate impact built from a case made in code.
#include <vector>

#include "lamina/setup/model.hpp"

namespace lamina::testing {

inline Case small_impact_case(double velocity, Symmetry symmetry, double spacing = 0.15e-3) {
  Case c;
  c.run.name = "small-impact";
  c.run.end_time = 1.0e-6;
  c.run.output_interval = 0.1e-6;
  c.model.spacing = spacing;
  c.model.symmetry = symmetry;
  c.projectile.diameter = 1.5e-3;
  c.projectile.velocity = velocity;
  c.projectile.material = "steel";
  c.target.size = {4.2e-3, 4.2e-3, 1.2e-3};
  c.target.material = "iso_plate";
  return c;
}

struct Sample {
  double time;
  Diagnostics d;
};

/// Run to end_time, sampling the diagnostics after every `every` steps.
inline std::vector<Sample> run_samples(Solver& solver, double end_time, int every = 1) {
  std::vector<Sample> out{{solver.time(), solver.diagnostics()}};
  while (solver.time() < end_time) {
    solver.step();
    if (solver.steps() % every == 0) out.push_back({solver.time(), solver.diagnostics()});
  }
  return out;
}

}  // namespace lamina::testing
