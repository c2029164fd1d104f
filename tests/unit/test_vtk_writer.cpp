#include "lamina/io/vtk_writer.hpp"
#include "lamina/run/particle_frames.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lamina/core/error.hpp"
#include "lamina/io/atomic_file.hpp"
#include "lamina/io/background_writer.hpp"
#include "lamina/particles/store.hpp"

namespace lamina {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Prints the mesh meshio reads as JSON: the independent reader checks the
// bytes, not the writer's own idea of them.
constexpr const char* meshio_script = R"(
import json, sys
import meshio
m = meshio.read(sys.argv[1])
print(json.dumps({
    "points": m.points.tolist(),
    "cells": [[c.type, c.data.tolist()] for c in m.cells],
    # meshio 7.0's raw-appended reader rewrites offsets in place and can then
    # mistake one array for another when an old and a new offset coincide (it
    # does for the laminate fields of this 3-particle frame; VTK's reader,
    # below, reads them right). Arrays it turns into NaN are left out.
    "point_data": {k: v.tolist() for k, v in m.point_data.items()
                   if not (v.dtype.kind == "f" and (v != v).any())},
    "dtypes": {k: str(v.dtype) for k, v in m.point_data.items()},
    "field_data": {k: v.tolist() for k, v in m.field_data.items()},
}))
)";

// The same through VTK's own reader, the one ParaView uses.
constexpr const char* vtk_script = R"(
import json, sys
import vtk
from vtk.util.numpy_support import vtk_to_numpy
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
if r.GetErrorCode() != 0:
    sys.exit(1)
g = r.GetOutput()
pd = g.GetPointData()
print(json.dumps({
    "points": vtk_to_numpy(g.GetPoints().GetData()).tolist(),
    "cell_types": [g.GetCellType(i) for i in range(g.GetNumberOfCells())],
    "point_data": {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).tolist()
                   for i in range(pd.GetNumberOfArrays())},
    "component_names": [pd.GetArray("stress").GetComponentName(k) for k in range(6)],
    "time": vtk_to_numpy(g.GetFieldData().GetArray("TimeValue")).tolist(),
}))
)";

// Checks a .pvd file is well-formed XML with Python's parser, printing the frames.
constexpr const char* pvd_script = R"(
import json, sys
import xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "VTKFile" and root.get("type") == "Collection"
print(json.dumps([[float(d.get("timestep")), d.get("file")]
                  for d in root.find("Collection").findall("DataSet")]))
)";

// Output of a shell command, or nothing if it failed.
std::optional<std::string> run(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return std::nullopt;
  std::string out;
  std::array<char, 4096> chunk;
  while (const std::size_t n = std::fread(chunk.data(), 1, chunk.size(), pipe)) {
    out.append(chunk.data(), n);
  }
  if (::pclose(pipe) != 0) return std::nullopt;
  return out;
}

// A Python interpreter that can import `module`: $LAMINA_PYTHON, python3 on
// the PATH, or the system one (a pyenv python3 on the PATH may lack the
// Debian packages).
// Looked up once per module: starting Python is the slow part of these tests.
std::optional<std::string> python_with(const std::string& module) {
  static std::map<std::string, std::optional<std::string>> found;
  if (const auto it = found.find(module); it != found.end()) return it->second;
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("LAMINA_PYTHON")) candidates.emplace_back(env);
  candidates.insert(candidates.end(), {"python3", "/usr/bin/python3"});
  for (const std::string& python : candidates) {
    if (run(python + " -c 'import " + module + "' >/dev/null 2>&1")) {
      return found[module] = python;
    }
  }
  return found[module] = std::nullopt;
}

class VtkWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("lamina-vtk-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Runs `script` on `file` with `python` and parses what it prints.
  json run_script(const std::string& python, const char* script, const fs::path& file) const {
    const fs::path script_path = dir_ / "read.py";
    write_file_atomically(script_path, script);
    const auto out = run(python + " '" + script_path.string() + "' '" + file.string() + "'");
    if (!out) {
      ADD_FAILURE() << "the reader failed on " << file;
      return json();
    }
    return json::parse(*out);
  }

  fs::path dir_;
};

// Three owned particles with values that differ in every field, and one ghost
// that must not appear in the output.
ParticleStore sample_store() {
  ParticleStore s;
  s.add({0.0, 0.0, 0.0}, {1.0, 2.0, 3.0}, 1e-6, 1600.0, 2e-4, 1e-4, 0, 0);
  s.add({1e-3, 0.0, 0.0}, {-4.0, 5.0, -6.0}, 2e-6, 1550.0, 2.1e-4, 1e-4, 1, 1);
  s.add({0.0, 2e-3, -3e-3}, {0.25, -0.5, 0.75}, 3e-6, 1500.0, 2.2e-4, 1e-4, 2, 1);
  for (std::size_t i = 0; i < s.owned(); ++i) {
    const double k = static_cast<double>(i + 1);
    s.position[i] += Vec3{1e-5 * k, -2e-5 * k, 3e-5 * k};
    s.pressure[i] = 1e6 * k;
    // Voigt xx, yy, zz, yz, xz, xy = 1, 2, 3, 4, 5, 6 (x 10^6 k): each distinct.
    s.stress[i] = Sym3{1e6 * k, 2e6 * k, 3e6 * k, 4e6 * k, 5e6 * k, 6e6 * k};
    s.internal_energy[i] = 10.0 * k;
    s.id[i] = static_cast<std::uint32_t>(100 + i);
  }
  s.held[1] = 1;
  const GhostLink link{.source = 0, .planes = 1};
  s.add_ghosts(&link, 1, {MirrorPlane{.axis = 0, .offset = -1.0}});
  return s;
}

// `count` owned particles whose every output field differs from one particle
// to the next (so that a chunk written in the wrong place shows), and a ghost
// (if there is a particle to mirror) that must not appear in the output.
ParticleStore varied_store(std::size_t count) {
  ParticleStore s;
  s.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double k = static_cast<double>(i + 1);
    s.add({1e-4 * k, -2e-4 * k, 3e-4 * k}, {k, -0.5 * k, 0.25 * k}, 1e-9 * k, 1500.0 + k,
          2e-4 + 1e-9 * k, 1e-4, static_cast<std::int32_t>(i % 3),
          static_cast<std::int32_t>(i % 2));
    s.position[i] += Vec3{1e-7 * k, 2e-7 * k, -3e-7 * k};
    s.pressure[i] = 1e3 * k;
    s.stress[i] = Sym3{1e3 * k, -2e3 * k, 3e3 * k, 4e2 * k, -5e2 * k, 6e2 * k};
    s.internal_energy[i] = 0.5 * k;
    s.held[i] = i % 5 == 0 ? 1 : 0;
    s.id[i] = static_cast<std::uint32_t>(7 * i + 1);
    s.ply[i] = static_cast<std::int32_t>(i % 9) - 1;
    s.interface[i] = static_cast<std::int32_t>(i % 4) - 1;
    s.ply_angle[i] = static_cast<float>(45 * (i % 4));
    s.damage[i] = static_cast<std::uint8_t>(i % 32);
    for (std::size_t m = 0; m < 5; ++m) {
      s.damage_time[i][m] = static_cast<float>(1e-9 * k * static_cast<double>(m + 1));
      s.shear_share[i][m] = static_cast<float>((i + m) % 100) / 100.0f;
    }
  }
  const GhostLink link{.source = 0, .planes = 1};
  if (count > 0) s.add_ghosts(&link, 1, {MirrorPlane{.axis = 0, .offset = -1.0}});
  return s;
}

// The frame written straight from the particles is the frame write_vtu makes
// of their fields in memory, to the byte: for no particles, a few, and more
// than one chunk of the writer (4096 points) with a part-filled last one.
TEST_F(VtkWriterTest, FrameFromTheStoreIsTheFrameOfItsFields) {
  for (const std::size_t count : {std::size_t{0}, std::size_t{3}, std::size_t{2 * 4096 + 123}}) {
    ParticleStore s = varied_store(count);
    const double time = 3.25e-6;
    const fs::path reference = dir_ / "reference.vtu";
    const fs::path target = dir_ / "frame.vtu";
    fs::remove(target);
    write_vtu(reference, owned_positions(s), particle_fields(s), time);

    AtomicFile frame = write_particle_frame(target, s, time);
    EXPECT_FALSE(fs::exists(target)) << "a frame appears only on commit()";
    // As in a run: committed on the writer's thread while the particles move on.
    BackgroundWriter writer;
    writer.submit_commit(std::move(frame));
    for (std::size_t i = 0; i < s.owned(); ++i) {
      s.position[i].x += 1.0;
      s.velocity[i].y -= 1.0;
      s.stress[i].xx *= 2.0;
      s.damage[i] = 0;
    }
    writer.wait();
    ASSERT_TRUE(fs::exists(target)) << count << " particles";
    const std::string expected = read_file(reference);
    const std::string written = read_file(target);
    ASSERT_EQ(written.size(), expected.size()) << count << " particles";
    const auto [at, _] = std::mismatch(written.begin(), written.end(), expected.begin());
    EXPECT_EQ(at, written.end()) << count << " particles: the files differ from byte "
                                 << (at - written.begin());
    if (count > 0) {
      write_vtu(reference, owned_positions(s), particle_fields(s), time);
      EXPECT_NE(read_file(reference), written) << "the particles did move on";
    }
  }
}

TEST(VtkParticleFields, OwnedParticlesOnlyInVtkTensorOrder) {
  const ParticleStore s = sample_store();
  const std::vector<PointField> fields = particle_fields(s);
  std::vector<std::string> names;
  for (const PointField& f : fields) {
    names.push_back(f.name);
    EXPECT_EQ(f.size(), s.owned() * static_cast<std::size_t>(f.components)) << f.name;
  }
  std::vector<std::string> expected_names{
      "id",       "body",   "material",  "velocity",  "displacement",    "density",
      "pressure", "stress", "von_mises", "mass",      "internal_energy", "smoothing",
      "held",     "ply",    "ply_angle", "interface", "damage"};
  for (const char* mode :
       {"fiber_tension", "fiber_compression", "matrix_cracking", "matrix_crushing", "delamination"})
    for (const char* prefix : {"damage_", "onset_", "shear_share_"})
      expected_names.push_back(std::string(prefix) + mode);
  EXPECT_EQ(names, expected_names);
  EXPECT_EQ(owned_positions(s).size(), 3u);

  const auto& stress = std::get<std::vector<double>>(fields[7].values);
  EXPECT_EQ(fields[7].components, 6);
  // Particle 1 (k = 2): XX YY ZZ XY YZ XZ from Voigt xx yy zz yz xz xy.
  EXPECT_EQ(std::vector<double>(stress.begin() + 6, stress.begin() + 12),
            (std::vector<double>{2e6, 4e6, 6e6, 12e6, 8e6, 10e6}));

  // sigma_vm^2 = 1/2 [(sxx-syy)^2 + (syy-szz)^2 + (szz-sxx)^2] + 3 (syz^2 + sxz^2 + sxy^2).
  const auto& von_mises = std::get<std::vector<double>>(fields[8].values);
  const double expected = 1e6 * std::sqrt(0.5 * (1 + 1 + 4) + 3 * (16 + 25 + 36));
  EXPECT_NEAR(von_mises[0], expected, 1e-9 * expected);

  const auto& displacement = std::get<std::vector<double>>(fields[4].values);
  // The rounding of position + offset - position, far below a micrometre.
  EXPECT_NEAR(displacement[6], 3e-5, 1e-18);
  EXPECT_NEAR(displacement[7], -6e-5, 1e-18);
  EXPECT_NEAR(displacement[8], 9e-5, 1e-18);
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(fields[12].values),
            (std::vector<std::uint8_t>{0, 1, 0}));
}

TEST_F(VtkWriterTest, MeshioReadsPointsAndFields) {
  const auto python = python_with("meshio");
  if (!python) GTEST_SKIP() << "python3 with meshio not found";

  const ParticleStore s = sample_store();
  std::vector<PointField> fields = particle_fields(s);
  // Fields a later caller appends, in the types not covered above.
  fields.push_back(
      {.name = "extra_int", .unit = "", .values = std::vector<std::int32_t>{-1, 0, 7}});
  fields.push_back(
      {.name = "extra_float", .unit = "1", .values = std::vector<float>{0.f, .5f, 1.f}});
  const fs::path file = dir_ / "frame.vtu";
  write_vtu(file, owned_positions(s), fields, 1.25e-6);

  const json m = run_script(*python, meshio_script, file);
  ASSERT_TRUE(m.is_object());
  ASSERT_EQ(m["points"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(m["points"][i].get<std::vector<double>>(),
              (std::vector<double>{s.position[i].x, s.position[i].y, s.position[i].z}));
  }
  ASSERT_EQ(m["cells"].size(), 1u);
  EXPECT_EQ(m["cells"][0][0], "vertex");
  EXPECT_EQ(m["cells"][0][1], json::parse("[[0], [1], [2]]"));

  const json& pd = m["point_data"];
  EXPECT_EQ(pd["velocity"], json::parse("[[1, 2, 3], [-4, 5, -6], [0.25, -0.5, 0.75]]"));
  EXPECT_EQ(pd["stress"][2].get<std::vector<double>>(),
            (std::vector<double>{3e6, 6e6, 9e6, 18e6, 12e6, 15e6}));
  EXPECT_EQ(pd["id"], json::parse("[100, 101, 102]"));
  EXPECT_EQ(pd["body"], json::parse("[0, 1, 1]"));
  EXPECT_EQ(pd["material"], json::parse("[0, 1, 2]"));
  EXPECT_EQ(pd["held"], json::parse("[0, 1, 0]"));
  EXPECT_EQ(pd["mass"], json::parse("[1e-6, 2e-6, 3e-6]"));
  EXPECT_EQ(pd["density"], json::parse("[1600, 1550, 1500]"));
  EXPECT_EQ(pd["pressure"], json::parse("[1e6, 2e6, 3e6]"));
  EXPECT_EQ(pd["internal_energy"], json::parse("[10, 20, 30]"));
  EXPECT_EQ(pd["smoothing"], json::parse("[2e-4, 2.1e-4, 2.2e-4]"));
  EXPECT_EQ(pd["extra_int"], json::parse("[-1, 0, 7]"));
  EXPECT_EQ(pd["extra_float"], json::parse("[0, 0.5, 1]"));
  EXPECT_EQ(pd["displacement"][0].size(), 3u);
  EXPECT_EQ(pd["von_mises"].size(), 3u);

  const json& types = m["dtypes"];
  EXPECT_EQ(types["id"], "uint32");
  EXPECT_EQ(types["body"], "int32");
  EXPECT_EQ(types["held"], "uint8");
  EXPECT_EQ(types["extra_float"], "float32");
  EXPECT_EQ(types["damage"], "uint8");
  EXPECT_EQ(types["stress"], "float64");

  EXPECT_EQ(m["field_data"]["TimeValue"], json::parse("[1.25e-6]"));
}

TEST_F(VtkWriterTest, VtkReaderAsInParaViewReadsTheFrame) {
  const auto python = python_with("vtk");
  if (!python) GTEST_SKIP() << "python3 with VTK not found";

  const ParticleStore s = sample_store();
  const fs::path file = dir_ / "frame.vtu";
  write_vtu(file, owned_positions(s), particle_fields(s), 2.5);

  const json v = run_script(*python, vtk_script, file);
  ASSERT_TRUE(v.is_object());
  ASSERT_EQ(v["points"].size(), 3u);
  EXPECT_EQ(v["points"][1].get<std::vector<double>>(),
            (std::vector<double>{s.position[1].x, s.position[1].y, s.position[1].z}));
  EXPECT_EQ(v["cell_types"], json::parse("[1, 1, 1]"));
  EXPECT_EQ(v["point_data"]["velocity"][1], json::parse("[-4, 5, -6]"));
  EXPECT_EQ(v["point_data"]["stress"][0].get<std::vector<double>>(),
            (std::vector<double>{1e6, 2e6, 3e6, 6e6, 4e6, 5e6}));
  EXPECT_EQ(v["point_data"]["id"], json::parse("[100, 101, 102]"));
  EXPECT_EQ(v["component_names"], json::parse(R"(["XX", "YY", "ZZ", "XY", "YZ", "XZ"])"));
  EXPECT_EQ(v["time"], json::parse("[2.5]"));
}

TEST_F(VtkWriterTest, EmptyFrameIsValid) {
  const ParticleStore empty;
  const fs::path file = dir_ / "empty.vtu";
  write_vtu(file, owned_positions(empty), particle_fields(empty), 0.0);
  EXPECT_NE(read_file(file).find("NumberOfPoints=\"0\""), std::string::npos);
  if (const auto python = python_with("vtk")) {
    EXPECT_EQ(run_script(*python, vtk_script, file)["points"].size(), 0u);
  }
}

TEST_F(VtkWriterTest, FieldOfWrongSizeIsRefused) {
  const ParticleStore s = sample_store();
  std::vector<PointField> fields = particle_fields(s);
  fields.push_back({.name = "short", .unit = "", .values = std::vector<double>{1.0}});
  const fs::path file = dir_ / "bad.vtu";
  EXPECT_THROW(write_vtu(file, owned_positions(s), fields, 0.0), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file));
}

TEST_F(VtkWriterTest, UnwritableOutputThrowsIoError) {
  const ParticleStore s = sample_store();
  EXPECT_THROW(write_vtu(dir_ / "missing" / "frame.vtu", owned_positions(s), {}, 0.0), IoError);
}

TEST_F(VtkWriterTest, PvdListsFramesAfterEachOneAndResumes) {
  const ParticleStore s = sample_store();
  const fs::path pvd_path = dir_ / "particles.pvd";
  PvdWriter pvd(pvd_path);
  EXPECT_EQ(pvd.frame_file_name(12), "particles_000012.vtu");

  pvd.write_frame(0, 0.0, owned_positions(s), particle_fields(s));
  ASSERT_TRUE(fs::exists(dir_ / "particles_000000.vtu"));
  // Listed as soon as written: a run killed now leaves a usable collection.
  EXPECT_EQ(PvdWriter::resume(pvd_path).frames().size(), 1u);
  pvd.write_frame(1, 1e-6, owned_positions(s), particle_fields(s));
  pvd.write_frame(2, 2e-6, owned_positions(s), particle_fields(s));
  ASSERT_TRUE(fs::exists(dir_ / "particles_000002.vtu"));

  // A simple parse: every frame is one DataSet element with its time and file.
  const std::string text = read_file(pvd_path);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("<DataSet timestep=\"1e-06\" group=\"\" part=\"0\" "
                      "file=\"particles_000001.vtu\"/>"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("</Collection>\n</VTKFile>\n"), std::string::npos);

  if (const auto python = python_with("xml")) {
    EXPECT_EQ(run_script(*python, pvd_script, pvd_path),
              json::parse(R"([[0, "particles_000000.vtu"], [1e-6, "particles_000001.vtu"],
                              [2e-6, "particles_000002.vtu"]])"));
  }

  // Restart from a checkpoint at 1e-6: frame 2 is written again.
  PvdWriter resumed = PvdWriter::resume(pvd_path);
  ASSERT_EQ(resumed.frames().size(), 3u);
  EXPECT_EQ(resumed.frames()[1].time, 1e-6);
  EXPECT_EQ(resumed.frames()[1].file, "particles_000001.vtu");
  resumed.drop_after(1e-6);
  EXPECT_EQ(resumed.frames().size(), 2u);
  resumed.write_frame(2, 2.5e-6, owned_positions(s), particle_fields(s));
  resumed.write_frame(2, 2.5e-6, owned_positions(s), particle_fields(s));
  const PvdWriter again = PvdWriter::resume(pvd_path);
  ASSERT_EQ(again.frames().size(), 3u) << "writing a frame twice lists it once";
  EXPECT_EQ(again.frames()[2].time, 2.5e-6);
}

TEST_F(VtkWriterTest, ResumeRefusesWhatIsNotACollection) {
  EXPECT_THROW(PvdWriter::resume(dir_ / "absent.pvd"), IoError);
  write_file_atomically(dir_ / "other.pvd", "<VTKFile type=\"UnstructuredGrid\"></VTKFile>");
  EXPECT_THROW(PvdWriter::resume(dir_ / "other.pvd"), IoError);
  write_file_atomically(dir_ / "bad.pvd",
                        "<VTKFile type=\"Collection\"><Collection>"
                        "<DataSet timestep=\"soon\" file=\"a.vtu\"/></Collection></VTKFile>");
  EXPECT_THROW(PvdWriter::resume(dir_ / "bad.pvd"), IoError);
}

}  // namespace
}  // namespace lamina
