#pragma once
/// The resolved case: every setting of a run (core/case.hpp) and its
/// materials (solver/material.hpp, MaterialSpec), in SI units, with every
/// default filled in. The case-file reader (setup/case_reader) builds it and
/// the writer (setup/case_writer) writes it back beside the results. It sits
/// here, above solver/, because a material is made of the plug-in parameter
/// structs that live with their models in materials/ and damage/.
#include <map>
#include <string>

#include "lamina/core/case.hpp"
#include "lamina/solver/material.hpp"

namespace lamina {

struct Case {
  std::string source;  ///< the file it came from ("" when built in code)
  RunSettings run;
  ModelSettings model;
  SphSettings sph;
  ContactSettings contact;
  ProjectileSpec projectile;
  TargetSpec target;
  LaminateSpec laminate;
  OutputSettings output;
  CheckpointSettings checkpoint;
  /// Materials defined or overridden in the case file, by name; the library
  /// supplies the rest (setup/library.hpp). setup/case_reader also copies in
  /// the library materials that the projectile and target use.
  std::map<std::string, MaterialSpec> materials;

  bool operator==(const Case&) const = default;
};

}  // namespace lamina
