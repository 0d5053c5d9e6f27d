// The onboard policy table (CSV, HDF5, C header compiled and run) and the display fields.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/rl/onboard_table.hpp"
#include "hopnav/rl/value_maps.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::rl;

namespace {

PolicyFile table_policy(const mesh::TriMesh& m) {
  PolicyFile p;
  p.scenario = "flat";
  p.grid.headings = 8;
  p.grid.speeds = 10;
  p.grid.v_min_m_s = 0.03;
  p.grid.v_max_m_s = 0.2;
  p.t_max_s = 8 * 3600.0;
  p.table.best_action.resize(m.num_faces());
  p.table.value.resize(m.num_faces());
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    p.table.best_action(f) = static_cast<int>((7 * f + 3) % 80);
    p.table.value(f) = 0.01 * static_cast<double>(f);
  }
  return p;
}

}  // namespace

TEST(OnboardTable, CsvAndHdf5HoldEveryFacet) {
  const mesh::TriMesh m = test::box_mesh(40.0, 30.0, 20.0);
  const PolicyFile p = table_policy(m);
  const OnboardTable t = onboard_table(p, m);
  ASSERT_EQ(t.centroid_m.rows(), m.num_faces());
  const test::TempDir dir;
  write_onboard_csv(t, dir / "t.csv");
  std::istringstream csv(core::read_file(dir / "t.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "facet,cx_m,cy_m,cz_m,action,psi_deg,speed_m_s,value");
  int rows = 0;
  while (std::getline(csv, line)) {
    int facet = 0, action = 0;
    double cx = 0, cy = 0, cz = 0, psi = 0, speed = 0, value = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%d,%lf,%lf,%lf", &facet, &cx, &cy, &cz, &action, &psi, &speed, &value), 8);
    EXPECT_EQ(facet, rows);
    EXPECT_EQ(action, p.table.best_action(facet));
    EXPECT_NEAR(cx, t.centroid_m(facet, 0), 1e-6);
    EXPECT_DOUBLE_EQ(psi, p.grid.psi_deg(action));
    EXPECT_NEAR(speed, p.grid.speed_m_s(action), 1e-9);
    ++rows;
  }
  EXPECT_EQ(rows, m.num_faces());
  write_onboard_hdf5(t, dir / "t.h5");
  const core::H5File h(dir / "t.h5", core::H5File::Mode::read);
  const auto action = h.read_uint8("/action");
  ASSERT_EQ(action.size(), static_cast<std::size_t>(m.num_faces()));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) EXPECT_EQ(action[static_cast<std::size_t>(f)], p.table.best_action(f));
  EXPECT_EQ(h.read_doubles("/grid/speed_m_s").size(), 10u);
  EXPECT_EQ(*h.string_attribute("/", "scenario"), "flat");
  // A table of another mesh is refused.
  EXPECT_THROW(onboard_table(table_policy(test::plate(1.0)), m), InputError);
}

TEST(OnboardTable, CHeaderCompilesAndLooksUpTheTable) {
  if (std::system("cc --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no C compiler (cc) on PATH";
  const mesh::TriMesh m = test::box_mesh(40.0, 30.0, 20.0);
  const PolicyFile p = table_policy(m);
  const OnboardTable t = onboard_table(p, m);
  const test::TempDir dir;
  const HeaderSize size = write_onboard_header(t, dir / "policy_table.h", "rover");
  EXPECT_EQ(size.table_bytes, static_cast<std::size_t>(m.num_faces()) * 7 + 8 * (6 + 8 + 10));
  EXPECT_LT(size.quantization_m, 1e-3);
  // A C program that looks every centroid up (slightly displaced) and prints the actions.
  std::ostringstream c;
  c << "#include <stdio.h>\n#include \"policy_table.h\"\nint main(void) {\n";
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    c << "  printf(\"%d\\n\", rover_lookup(" << t.centroid_m(f, 0) + 0.01 << ", " << t.centroid_m(f, 1) << ", " << t.centroid_m(f, 2)
      << "));\n";
  }
  c << "  return ROVER_FACETS == " << m.num_faces() << " ? 0 : 1;\n}\n";
  dir.write("main.c", c.str());
  const std::string d = dir.path().string();
  ASSERT_EQ(std::system(("cc -std=c99 -Wall -Wextra -Werror -o " + d + "/lookup " + d + "/main.c").c_str()), 0);
  ASSERT_EQ(std::system((d + "/lookup > " + d + "/out.txt").c_str()), 0);
  std::istringstream out(core::read_file(dir / "out.txt"));
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    int a = -1;
    out >> a;
    EXPECT_EQ(a, p.table.best_action(f)) << "facet " << f;
  }
  EXPECT_THROW(write_onboard_header(t, dir / "x.h", "9bad"), InputError);
}

TEST(ValueMaps, DisplayFieldsNeedWhatTheyShow) {
  mesh::VertexFieldTable fields;
  fields.names = {"slope_deg", "geopotential_m2_s2", "roughness_2m_deg"};
  fields.values = Eigen::MatrixXd::Random(10, 3).cwiseAbs();
  const DisplayField slope = display_field(fields, "slope", nullptr);
  EXPECT_EQ(slope.range.lo, 0.0);
  EXPECT_GE(slope.range.hi, 90.0);
  const DisplayField g = display_field(fields, "geopotential", nullptr);
  EXPECT_EQ(g.range.lo, fields.values.col(1).minCoeff());
  EXPECT_EQ(g.range.hi, fields.values.col(1).maxCoeff());
  EXPECT_THROW(display_field(fields, "value", nullptr), InputError);
  EXPECT_THROW(display_field(fields, "colour", nullptr), InputError);
  fields.names.push_back("time_to_goal_s");
  fields.values.conservativeResize(10, 4);
  fields.values.col(3).setConstant(7200.0);
  PolicyFile p;
  p.t_max_s = 8 * 3600.0;
  p.horizon_s = 8 * 3600.0;
  const DisplayField time = display_field(fields, "time", &p);
  EXPECT_DOUBLE_EQ(time.values(0), 2.0);  // hours
  EXPECT_DOUBLE_EQ(time.range.hi, 8.0);
}
