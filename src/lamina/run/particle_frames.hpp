#pragma once
/// The particles' frames: the store's fields that the field registry puts in
/// frames, by their names and units, written through the VTK format of
/// io/vtk_writer.hpp.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "lamina/core/tensor.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/vtk_writer.hpp"

namespace lamina {

class ParticleStore;

/// The standard output fields of the owned particles: those the field
/// registry puts in frames (particle_field_table, particles/store.hpp), in
/// its frame places, with displacement after velocity and von_mises after
/// stress; today id, body, material, velocity, displacement, density,
/// pressure, stress, von_mises, mass, internal_energy, smoothing, held, ply,
/// ply_angle, interface, damage, then damage_<mode>, onset_<mode> and
/// shear_share_<mode> for each damage mode (damage/chang_chang.hpp). The
/// stress is given in VTK's symmetric tensor order XX, YY, ZZ, XY, YZ, XZ
/// (the store's is Voigt xx, yy, zz, yz, xz, xy). Callers append their own
/// fields to the result.
std::vector<PointField> particle_fields(const ParticleStore& store);

/// The positions of the owned particles, the points that go with particle_fields.
std::span<const Vec3> owned_positions(const ParticleStore& store);

/// Write the frame of the owned particles at `time` (points: their positions;
/// fields: particle_fields, the same bytes as write_vtu of those) straight from
/// the store, a field at a time through a small buffer, so that no copy of the
/// particles is made. Returns the file uncommitted: nothing appears at `path`
/// until the caller's commit(), which needs the store no more and may run on
/// another thread (io/background_writer.hpp). IoError if it can't be written.
AtomicFile write_particle_frame(const std::filesystem::path& path, const ParticleStore& store,
                                double time);

/// The .pvtu of a frame written in `pieces` (write_particle_frame of each
/// rank's owned particles), its fields those of `store` (any rank's).
void write_particle_pieces_file(const std::filesystem::path& path, const ParticleStore& store,
                                const std::vector<std::string>& pieces, double time);

}  // namespace lamina
