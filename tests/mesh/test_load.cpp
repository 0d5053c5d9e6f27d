#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "hopnav/mesh/validate.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::mesh;
using namespace hopnav::core;
using hopnav::test::TempDir;

namespace {

double volume_km3(const TriMesh& m) { return mass_properties(m, 1.0).volume_m3 * 1e-9; }

void expect_sound(const TriMesh& m) {
  const MeshReport r = validate_mesh(m);
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.manifold());
  EXPECT_TRUE(r.outward());
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.self_intersections, 0);
  EXPECT_EQ(r.degenerate_faces, 0);
  EXPECT_TRUE(r.problems().empty()) << r.problems().front();
}

}  // namespace

TEST(Load, ItokawaPlyAndRawObjGiveTheSameGeometry) {
  HOPNAV_SHAPE_OR_SKIP(ply, "itokawa_gaskell64q_49152f.ply");
  HOPNAV_SHAPE_OR_SKIP(obj, "itokawa_gaskell64q_49152f_raw25350v.obj");
  const LoadedMesh a = load_mesh(ply);
  const LoadedMesh b = load_mesh(obj);
  EXPECT_EQ(a.units.name(), "km");
  EXPECT_TRUE(a.units.detected);
  ASSERT_EQ(a.mesh.num_vertices(), 24578);
  ASSERT_EQ(b.mesh.num_vertices(), 24578);
  EXPECT_EQ(a.mesh.num_faces(), 49152);
  EXPECT_EQ(b.mesh.num_faces(), 49152);
  const auto va = hopnav::test::sorted_vertices(a.mesh);
  const auto vb = hopnav::test::sorted_vertices(b.mesh);
  double worst = 0.0;
  for (std::size_t i = 0; i < va.size(); ++i) {
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(va[i][c] - vb[i][c]));
  }
  EXPECT_LT(worst, 1e-3);  // metres; both files hold the same 5-decimal km coordinates
  EXPECT_NEAR(volume_km3(a.mesh) / 0.0177856, 1.0, 1e-5);
  EXPECT_NEAR(volume_km3(b.mesh) / 0.0177856, 1.0, 1e-5);
  expect_sound(a.mesh);
  expect_sound(b.mesh);
}

TEST(Load, PdsTabOneBasedItokawaRadarModel) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_ostro_radar_12192f.tab");
  const LoadedMesh m = load_mesh(path);
  EXPECT_EQ(m.format, "pds-tab");
  EXPECT_EQ(m.mesh.num_vertices(), 6098);
  EXPECT_EQ(m.mesh.num_faces(), 12192);
  EXPECT_NE(std::find(m.notes.begin(), m.notes.end(), "facet indices are 1-based (no index 0 occurs)"), m.notes.end());
  EXPECT_GT(volume_km3(m.mesh), 0.0);
  EXPECT_NEAR(volume_km3(m.mesh), 0.02406, 0.0005);
}

TEST(Load, PdsTabZeroBasedEros) {
  HOPNAV_SHAPE_OR_SKIP(path, "eros_thomas_7790f.tab");
  const LoadedMesh m = load_mesh(path);
  EXPECT_EQ(m.mesh.num_vertices(), 3897);
  EXPECT_EQ(m.mesh.num_faces(), 7790);
  EXPECT_NE(std::find(m.notes.begin(), m.notes.end(), "facet indices are 0-based (an index 0 occurs)"), m.notes.end());
  EXPECT_GT(volume_km3(m.mesh), 2000.0);  // Eros is about 2500 km^3
  EXPECT_EQ(m.units.name(), "km");
}

TEST(Load, PlateFormatEros1708) {
  HOPNAV_SHAPE_OR_SKIP(path, "eros_thomas_1708f.txt");
  const LoadedMesh m = load_mesh(path);
  EXPECT_EQ(m.format, "plate");
  EXPECT_EQ(m.mesh.num_vertices(), 856);
  EXPECT_EQ(m.mesh.num_faces(), 1708);
  // The trajectory oracle states V = 2491.6158371488 km^3 for this mesh.
  EXPECT_NEAR(volume_km3(m.mesh) / 2491.6158371488, 1.0, 1e-9);
}

TEST(Load, IcqFileFromTheGaskellGrid) {
  // The raw OBJ lists its vertices in ICQ order (6 x 65^2 rows); write them as an ICQ file.
  HOPNAV_SHAPE_OR_SKIP(obj, "itokawa_gaskell64q_49152f_raw25350v.obj");
  std::ifstream in(obj);
  std::ostringstream icq;
  icq << "        64\n";
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) {
      icq << line.substr(2) << "\n";
      ++rows;
    }
  }
  ASSERT_EQ(rows, 6 * 65 * 65);
  TempDir dir;
  const auto path = dir.write("itokawa.icq", icq.str());
  const LoadedMesh m = load_mesh(path);
  EXPECT_EQ(m.format, "icq");
  EXPECT_EQ(m.mesh.num_vertices(), 6 * 64 * 64 + 2);
  EXPECT_EQ(m.mesh.num_faces(), 12 * 64 * 64);
  expect_sound(m.mesh);
  // Same surface as the PLY up to the diagonal choice and which copy of an edge vertex is kept.
  EXPECT_NEAR(volume_km3(m.mesh) / 0.0177856, 1.0, 2e-3);
}

TEST(Load, TetgenNodeFacePair) {
  const TriMesh box = hopnav::test::box_mesh(2.0, 3.0, 4.0);
  std::ostringstream node, face;
  node << "# a box\n" << box.num_vertices() << " 3 0 0\n";
  for (Eigen::Index i = 0; i < box.num_vertices(); ++i) {
    node << i + 1 << " " << box.vertices(i, 0) << " " << box.vertices(i, 1) << " " << box.vertices(i, 2) << "\n";
  }
  face << box.num_faces() << " 1\n";
  for (Eigen::Index f = 0; f < box.num_faces(); ++f) {
    face << f + 1 << " " << box.faces(f, 0) + 1 << " " << box.faces(f, 1) + 1 << " " << box.faces(f, 2) + 1 << " -1\n";
  }
  TempDir dir;
  dir.write("box.node", node.str());
  const auto path = dir.write("box.face", face.str());
  LoadOptions options;
  options.units = Units::m;
  const LoadedMesh m = load_mesh(path, options);
  EXPECT_EQ(m.format, "tetgen");
  EXPECT_EQ(m.mesh.num_faces(), 12);
  EXPECT_NEAR(mass_properties(m.mesh, 1.0).volume_m3, 24.0, 1e-12);
  EXPECT_FALSE(m.units.detected);
}

TEST(Load, UnitsAutoAndExplicit) {
  TempDir dir;
  const auto small = dir.write("small.tab", hopnav::test::to_pds_tab(hopnav::test::box_mesh(0.5, 0.3, 0.2)));
  const LoadedMesh km = load_mesh(small);
  EXPECT_EQ(km.units.name(), "km");
  EXPECT_NEAR(km.mesh.vertices.col(0).maxCoeff(), 500.0, 1e-9);
  EXPECT_NE(km.units.line().find("auto"), std::string::npos);
  LoadOptions metres;
  metres.units = Units::m;
  const LoadedMesh m = load_mesh(small, metres);
  EXPECT_EQ(m.units.name(), "m");
  EXPECT_NEAR(m.mesh.vertices.col(0).maxCoeff(), 0.5, 1e-12);
  const auto big = dir.write("big.tab", hopnav::test::to_pds_tab(hopnav::test::box_mesh(535.0, 294.0, 209.0)));
  EXPECT_EQ(load_mesh(big).units.name(), "m");
  EXPECT_THROW(parse_units("miles"), InputError);
}

TEST(Load, WritersRoundTrip) {
  HOPNAV_SHAPE_OR_SKIP(path, "itokawa_gaskell_q16_3072f.obj");
  const TriMesh original = load_mesh(path).mesh;
  const double volume = mass_properties(original, 1.0).volume_m3;
  TempDir dir;
  for (const char* name : {"out.obj", "out.ply", "out.stl"}) {
    save_mesh(original, dir / name);
    LoadOptions metres;
    metres.units = Units::m;
    const LoadedMesh back = load_mesh(dir / name, metres);
    EXPECT_EQ(back.mesh.num_vertices(), original.num_vertices()) << name;
    EXPECT_EQ(back.mesh.num_faces(), original.num_faces()) << name;
    // assimp stores single precision: relative 1e-7 per coordinate.
    EXPECT_NEAR(mass_properties(back.mesh, 1.0).volume_m3 / volume, 1.0, 1e-5) << name;
    EXPECT_TRUE(validate_mesh(back.mesh).outward()) << name;
  }
  // Nothing but the outputs is left behind (no temporary files).
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 3);
  EXPECT_THROW(save_mesh(original, dir / "out.xyz"), InputError);
}

TEST(FileIo, AtomicWriteLeavesNoPartialFile) {
  TempDir dir;
  const auto target = dir / "result.txt";
  write_file_atomically(target, "first");
  {
    AtomicFile file(target);
    std::ofstream(file.temp_path()) << "half-written";
    // destroyed without commit: the old content stays
  }
  EXPECT_EQ(read_file(target), "first");
  EXPECT_THROW(write_file_atomically(dir / "missing-folder" / "x.txt", "x"), InputError);
}

TEST(Load, BinaryPlyWhoseDataStartsWithANewlineByte) {
  // assimp 5.2 drops a 0x0a byte right after "end_header" (its issue #5341); save_mesh avoids
  // writing one, and load_mesh falls back to PCL's reader for files that have one.
  TriMesh box = hopnav::test::box_mesh(2.0, 3.0, 4.0);
  std::uint32_t bits = 0x3f80000aU;  // a float whose little-endian first byte is 0x0a
  float x = 0.0f;
  std::memcpy(&x, &bits, 4);
  box.vertices.col(0).array() += static_cast<double>(x);
  TempDir dir;
  save_mesh(box, dir / "box.ply");
  LoadOptions metres;
  metres.units = Units::m;
  const LoadedMesh back = load_mesh(dir / "box.ply", metres);
  EXPECT_EQ(back.mesh.num_faces(), 12);
  EXPECT_NEAR(mass_properties(back.mesh, 1.0).volume_m3, 24.0, 1e-5);
  // A file as assimp itself writes it (first byte 0x0a) is still read, through PCL.
  std::string header = "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
                       "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n";
  std::string body;
  for (Eigen::Index i = 0; i < 8; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = static_cast<float>(box.vertices(i, c));
      body.append(reinterpret_cast<const char*>(&v), 4);
    }
  }
  for (Eigen::Index f = 0; f < 12; ++f) {
    body.push_back(3);
    for (int c = 0; c < 3; ++c) body.append(reinterpret_cast<const char*>(&box.faces(f, c)), 4);
  }
  ASSERT_EQ(static_cast<unsigned char>(body[0]), 0x0a);
  const auto raw = dir.write("raw.ply", header + body);
  const LoadedMesh fallback = load_mesh(raw, metres);
  EXPECT_EQ(fallback.format, "ply (pcl)");
  EXPECT_NEAR(mass_properties(fallback.mesh, 1.0).volume_m3, 24.0, 1e-5);
}
