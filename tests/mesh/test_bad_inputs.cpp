// Every malformed or unusable input gets an InputError that names the file and says what is wrong.
#include <gtest/gtest.h>

#include <random>

#include "hopnav/core/error.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/validate.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::mesh;
using hopnav::test::TempDir;

namespace {

/// Loads `path`, then requires a usable mesh; expects an InputError naming `path` whose text
/// contains `expected`.
void expect_error(const std::filesystem::path& path, const std::string& expected, bool validate = false,
                  std::filesystem::path named = {}) {
  if (named.empty()) named = path;
  try {
    const LoadedMesh m = load_mesh(path);
    if (validate) require_usable(validate_mesh(m.mesh), path.string());
    FAIL() << "no error for " << path << " (expected '" << expected << "')";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.source(), named.string()) << what;
    EXPECT_EQ(what.rfind(named.string() + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(expected), std::string::npos) << "message: " << what << "\nexpected: " << expected;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
  }
}

std::string box_tab() { return hopnav::test::to_pds_tab(hopnav::test::box_mesh()); }

std::string plate_of(const TriMesh& m, Eigen::Index faces) {
  std::ostringstream s;
  s << m.num_vertices() << " " << m.num_faces() << "\n";
  for (Eigen::Index i = 0; i < m.num_vertices(); ++i) s << m.vertices(i, 0) << " " << m.vertices(i, 1) << " " << m.vertices(i, 2) << "\n";
  for (Eigen::Index f = 0; f < faces; ++f) s << m.faces(f, 0) + 1 << " " << m.faces(f, 1) + 1 << " " << m.faces(f, 2) + 1 << "\n";
  return s.str();
}

}  // namespace

TEST(BadInput, EmptyFile) {
  TempDir d;
  expect_error(d.write("empty.obj", ""), "empty file");
  expect_error(d.write("empty.tab", ""), "empty file");
  expect_error(d.write("blank.tab", "\n\n  \n"), "unrecognized shape format");
}

TEST(BadInput, BinaryGarbage) {
  TempDir d;
  std::mt19937 gen(7);
  std::string bytes(4096, '\0');
  for (char& c : bytes) c = static_cast<char>(gen() & 0xff);
  expect_error(d.write("garbage.tab", bytes), "binary content");
  expect_error(d.write("garbage.obj", bytes), "control character");
}

TEST(BadInput, TruncatedFile) {
  TempDir d;
  const TriMesh box = hopnav::test::box_mesh();
  expect_error(d.write("short.txt", plate_of(box, 5)), "truncated");
  std::string tab = box_tab();
  expect_error(d.write("cut.tab", tab.substr(0, tab.size() - 3)), "line 20: expected 'f i j k', found 3 fields");
}

TEST(BadInput, IndexOutOfRange) {
  TempDir d;
  expect_error(d.write("range.tab", box_tab() + "f 1 2 99\n"), "vertex index 99 out of range (1..8)");
}

TEST(BadInput, NegativeIndex) {
  TempDir d;
  expect_error(d.write("negative.tab", box_tab() + "f -1 2 3\n"), "negative vertex index -1");
}

TEST(BadInput, NonFiniteCoordinate) {
  TempDir d;
  expect_error(d.write("nan.tab", "v nan 0 0\n" + box_tab()), "line 1: non-finite coordinate 'nan'");
  expect_error(d.write("inf.tab", "v 0 inf 0\n" + box_tab()), "non-finite coordinate 'inf'");
  expect_error(d.write("huge.tab", "v 0 1e999 0\n" + box_tab()), "out of range");
  expect_error(d.write("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n"), "non-finite");
}

TEST(BadInput, NotANumber) {
  TempDir d;
  expect_error(d.write("word.tab", "v 1.0 abc 2\n" + box_tab()), "line 1: not a number: 'abc'");
  expect_error(d.write("fraction.tab", box_tab() + "f 1 2 3.5\n"), "not an integer: '3.5'");
  expect_error(d.write("fields.tab", "v 1 2\n" + box_tab()), "expected 'v x y z', found 3 fields");
}

TEST(BadInput, FaceWithRepeatedIndices) {
  TempDir d;
  expect_error(d.write("repeat.tab", box_tab() + "f 1 1 2\n"), "1 degenerate face", true);
}

TEST(BadInput, OpenMesh) {
  TempDir d;
  std::string tab = box_tab();
  tab = tab.substr(0, tab.rfind("f "));  // drop the last face
  expect_error(d.write("open.tab", tab), "open mesh: 3 boundary edges", true);
}

TEST(BadInput, FlippedFaces) {
  TempDir d;
  TriMesh box = hopnav::test::box_mesh();
  std::swap(box.faces(0, 1), box.faces(0, 2));
  expect_error(d.write("flipped.tab", hopnav::test::to_pds_tab(box)), "inconsistent orientation: 3 edges", true);
  TriMesh inward = hopnav::test::box_mesh();
  flip_orientation(inward);
  expect_error(d.write("inward.tab", hopnav::test::to_pds_tab(inward)), "faces point inward", true);
}

TEST(BadInput, TwoDisjointBodies) {
  TempDir d;
  TriMesh a = hopnav::test::box_mesh();
  TriMesh b = hopnav::test::box_mesh(1, 1, 1, 3.0);
  TriMesh both;
  both.vertices.resize(16, 3);
  both.vertices << a.vertices, b.vertices;
  both.faces.resize(24, 3);
  both.faces << a.faces, (b.faces.array() + 8).matrix();
  expect_error(d.write("two.tab", hopnav::test::to_pds_tab(both)), "2 disjoint components (faces: 12 12)", true);
}

TEST(BadInput, NonManifoldEdge) {
  TempDir d;
  // A third face on the box edge 0-1 (to an extra vertex) makes that edge non-manifold.
  std::string tab = box_tab();
  tab = "v 0.5 -1 -1\n" + tab;  // becomes vertex 1; the box's vertices shift to 2..9
  std::string shifted;
  std::istringstream in(tab);
  std::string line;
  while (std::getline(in, line)) {
    if (line[0] == 'f') {
      int i, j, k;
      std::sscanf(line.c_str(), "f %d %d %d", &i, &j, &k);
      line = "f " + std::to_string(i + 1) + " " + std::to_string(j + 1) + " " + std::to_string(k + 1);
    }
    shifted += line + "\n";
  }
  shifted += "f 2 3 1\n";
  expect_error(d.write("nonmanifold.tab", shifted), "non-manifold: 1 edge shared by more than two faces (first: 1-2)", true);
}

TEST(BadInput, HugeCountsInHeader) {
  TempDir d;
  expect_error(d.write("huge.txt", "99999999999 5\n0 0 0\n"), "header declares 99999999999 vertices");
  expect_error(d.write("huge.icq", "1000000\n0 0 0\n"), "q = 1000000 needs 6(q+1)^2 vertex rows");
  expect_error(d.write("overflow.txt", "99999999999999999999 5\n"), "integer out of range");
  d.write("huge.node", "4000000000 3 0 0\n1 0 0 0\n");
  d.write("huge.face", "1 0\n1 1 1 1\n");
  expect_error(d / "huge.face", "header declares 4000000000 points", false, d / "huge.node");
}

TEST(BadInput, WrongExtension) {
  TempDir d;
  // PDS text under a PLY name: refused before assimp sees it.
  expect_error(d.write("table.ply", box_tab()), "not a PLY file");
  // An unknown extension whose content is not a known table.
  expect_error(d.write("shape.xyz", "hello world\n"), "unrecognized shape format for extension '.xyz'");
}

TEST(BadInput, MissingFile) {
  TempDir d;
  expect_error(d / "nowhere.obj", "no such file");
  d.write("lonely.face", "1 0\n1 1 2 3\n");
  expect_error(d / "lonely.face", "no such file", false, d / "lonely.node");
}

TEST(BadInput, DirectoryInsteadOfFile) {
  TempDir d;
  std::filesystem::create_directories(d / "folder.obj");
  expect_error(d / "folder.obj", "is a directory");
}

TEST(BadInput, PointCloudAsMesh) {
  TempDir d;
  expect_error(d.write("points.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                     "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n"),
               "point cloud");
}

TEST(BadInput, IcqErrors) {
  TempDir d;
  expect_error(d.write("zero.icq", "0\n"), "resolution q must be at least 1");
  expect_error(d.write("short.icq", "1\n0 0 0\n0 0 1\n"), "needs 6(q+1)^2 vertex rows");
  std::string rows = "1\n";
  for (int i = 0; i < 24; ++i) rows += "0 0 0\n";
  expect_error(d.write("extra.icq", rows + "1 2 3\n"), "unexpected content");
}
