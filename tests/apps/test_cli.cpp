// The hopnav executable: exit codes, one-line errors, help for every subcommand, JSON output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"

using hopnav::test::TempDir;

namespace {

struct Result {
  int code = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Result hopnav_run(const std::string& args) {
  TempDir dir;
  const std::string cmd = std::string(HOPNAV_BINARY) + " " + args + " >" + (dir / "out").string() + " 2>" +
                          (dir / "err").string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(dir / "out");
  r.err = slurp(dir / "err");
  return r;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Cli, VersionAndHelp) {
  const Result v = hopnav_run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_NE(v.out.find("hopnav 0."), std::string::npos);
  for (const char* cmd : {"info", "convert", "generate", "gravity", "propagate", "simulate", "preprocess", "sample"}) {
    const Result h = hopnav_run(std::string(cmd) + " --help");
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_NE(h.out.find("--threads"), std::string::npos) << cmd;
  }
  EXPECT_NE(hopnav_run("info --help").out.find("--units"), std::string::npos);
}

TEST(Cli, UsageErrorsExitOneWithOneLine) {
  const Result none = hopnav_run("");
  EXPECT_EQ(none.code, 1);
  const Result unknown = hopnav_run("frobnicate");
  EXPECT_EQ(unknown.code, 1);
  EXPECT_EQ(unknown.err.rfind("hopnav: error: ", 0), 0u) << unknown.err;
  EXPECT_EQ(lines(unknown.err), 1) << unknown.err;
  const Result units = hopnav_run("info x.obj --units miles");
  EXPECT_EQ(units.code, 1);
  EXPECT_EQ(units.err, "hopnav: error: --units: expected km, m or auto, got 'miles'\n");
}

TEST(Cli, MissingFileNamesTheFile) {
  const Result r = hopnav_run("info /nonexistent/shape.obj");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, "hopnav: error: /nonexistent/shape.obj: no such file\n");
  EXPECT_TRUE(r.out.empty());
}

TEST(Cli, GenerateInfoJsonAndConvert) {
  TempDir dir;
  const std::string body = (dir / "body.ply").string();
  const Result g = hopnav_run("generate --kind contact-binary --faces 5000 --seed 3 --out " + body);
  ASSERT_EQ(g.code, 0) << g.err;
  const Result info = hopnav_run("info " + body + " --json --threads 1");
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_NE(info.err.find("units: m (auto"), std::string::npos) << info.err;  // the unit is always printed
  const auto j = nlohmann::json::parse(info.out);
  for (const char* key : {"vertices", "faces", "boundary_edges", "closed", "manifold", "oriented", "outward",
                          "components", "degenerate_faces", "self_intersections", "volume_m3", "area_m2", "extent_m",
                          "centroid_m", "units_assumed"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["faces"], 20 * 16 * 16);
  EXPECT_TRUE(j["closed"].get<bool>());
  EXPECT_TRUE(j["outward"].get<bool>());
  EXPECT_EQ(j["self_intersections"], 0);
  EXPECT_NEAR(j["extent_m"][0].get<double>(), 535.0, 1e-3);
  EXPECT_EQ(j["units_assumed"], "m");

  const std::string coarse = (dir / "coarse.obj").string();
  const Result c = hopnav_run("convert " + body + " " + coarse + " --simplify 1000");
  ASSERT_EQ(c.code, 0) << c.err;
  const auto jc = nlohmann::json::parse(hopnav_run("info " + coarse + " --json").out);
  EXPECT_NEAR(jc["faces"].get<double>(), 1000.0, 10.0);
  EXPECT_TRUE(jc["outward"].get<bool>());
}

TEST(Cli, InfoReportsButConvertRejectsABrokenMesh) {
  TempDir dir;
  // A tetrahedron with one face missing.
  const auto open = dir.write("open.tab", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n");
  const Result info = hopnav_run("info " + open.string() + " --json --units m");
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["boundary_edges"], 3);
  EXPECT_FALSE(j["closed"].get<bool>());
  const std::string out = (dir / "fixed.obj").string();
  const Result bad = hopnav_run("convert " + open.string() + " " + out + " --units m");
  EXPECT_EQ(bad.code, 1);
  const std::string last = bad.err.substr(bad.err.rfind('\n', bad.err.size() - 2) + 1);
  EXPECT_EQ(last.rfind("hopnav: error: " + open.string() + ": open mesh: 3 boundary edges (first: 1-2", 0), 0u)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  const Result fixed = hopnav_run("convert " + open.string() + " " + out + " --units m --repair");
  ASSERT_EQ(fixed.code, 0) << fixed.err;
  EXPECT_NE(fixed.err.find("repair: filled 1 holes"), std::string::npos) << fixed.err;
  const auto jf = nlohmann::json::parse(hopnav_run("info " + out + " --json --units m").out);
  EXPECT_TRUE(jf["outward"].get<bool>());
}

TEST(Cli, GravityAtPointsWritesFullPrecisionCsv) {
  TempDir dir;
  // The D'Urso cuboid 20 x 10 x 10 m with a corner at the origin, in metres.
  const auto cuboid = dir.write("cuboid.tab",
                                "v 0 0 0\nv 20 0 0\nv 0 10 0\nv 20 10 0\nv 0 0 10\nv 20 0 10\nv 0 10 10\nv 20 10 10\n"
                                "f 1 3 2\nf 2 3 4\nf 5 6 7\nf 6 8 7\nf 1 2 5\nf 2 6 5\nf 3 7 4\nf 4 7 8\nf 1 5 3\nf 3 5 7\nf 2 4 6\nf 4 8 6\n");
  const auto points = dir.write("points.csv", "x,y,z\n0,0,0\n5,0,0\n");
  const std::string out = (dir / "out.csv").string();
  const Result r = hopnav_run("gravity " + cuboid.string() + " --units m --density 2670 --G 6.67259e-11 --points " +
                              points.string() + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(out);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "x,y,z,U,gx,gy,gz,laplacian");
  std::getline(in, row);
  std::replace(row.begin(), row.end(), ',', ' ');
  std::istringstream s(row);
  double x, y, z, u, gx, gy, gz, lap;
  s >> x >> y >> z >> u >> gx >> gy >> gz >> lap;
  EXPECT_NEAR(u, 3.19403761604211e-5, 1e-12 * 3.19403761604211e-5);
  EXPECT_NEAR(gx, 2.31329148957265e-6, 1e-12 * 2.31329148957265e-6);
  const Result bad = hopnav_run("gravity " + cuboid.string() + " --units m --density 2670 --points " +
                                dir.write("bad.csv", "x,y,z\n1,2\n").string() + " --out " + out);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("bad.csv: line 2: expected 3 values, found 2"), std::string::npos) << bad.err;
  const Result no_out = hopnav_run("gravity " + cuboid.string() + " --density 2670 --points " + points.string());
  EXPECT_EQ(no_out.code, 1);
  EXPECT_NE(no_out.err.find("--out: is required with --points"), std::string::npos) << no_out.err;
}

TEST(Cli, PropagateWritesTheTrajectory) {
  TempDir dir;
  const std::string body = (dir / "sphere.obj").string();
  ASSERT_EQ(hopnav_run("generate --kind sphere --radius 100 --faces 2000 --out " + body).code, 0);
  const std::string out = (dir / "traj.csv").string();
  const Result r = hopnav_run("propagate " + body + " --density 2000 --state 300,0,0,0,0.02,0 --duration 3600 --dt-out 60 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(out);
  std::string line;
  int rows = -1;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 61);
  const Result inside = hopnav_run("propagate " + body + " --density 2000 --state 0,0,0,0,0,0 --duration 10 --dt-out 1 --out " + out);
  EXPECT_EQ(inside.code, 1);
  EXPECT_NE(inside.err.find("inside the body"), std::string::npos) << inside.err;
}

TEST(Cli, SimulateWritesSummaryAndPaths) {
  TempDir dir;
  const std::string body = (dir / "sphere.obj").string();
  ASSERT_EQ(hopnav_run("generate --kind sphere --radius 100 --faces 2000 --out " + body).code, 0);
  const std::string summary = (dir / "summary.csv").string(), paths = (dir / "paths.csv").string();
  const std::string args = "simulate " + body + " --density 2000 --period-hours 6 --from 0,0,101 --hop 30,0.03 --runs 5 --seed 4";
  const Result r = hopnav_run(args + " --summary " + summary + " --out " + paths);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("5 hops:"), std::string::npos) << r.err;
  std::ifstream in(summary);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "run,outcome,rest_x,rest_y,rest_z,rest_facet,time_s,bounces,slide_m,gm_scale");
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    int run = -1, facet = -1, bounces = -1;
    std::string outcome;
    double x, y, z, t;
    s >> run >> outcome >> x >> y >> z >> facet >> t >> bounces;
    EXPECT_EQ(outcome, "settled");
    EXPECT_NEAR(std::sqrt(x * x + y * y + z * z), 100.0, 0.5);  // on the (faceted) sphere
    EXPECT_GE(facet, 0);
    EXPECT_GT(t, 0.0);
    EXPECT_GE(bounces, 1);
  }
  EXPECT_EQ(rows, 5);
  const std::string first = slurp(paths);
  EXPECT_EQ(first.rfind("run,t,x,y,z\n", 0), 0u);
  // Same seed, one thread: the same bytes.
  ASSERT_EQ(hopnav_run(args + " --threads 1 --out " + paths).code, 0);
  EXPECT_EQ(slurp(paths), first);
  const std::string ply = (dir / "paths.ply").string();
  ASSERT_EQ(hopnav_run(args + " --out " + ply).code, 0);
  EXPECT_NE(slurp(ply).find("element edge"), std::string::npos);
  const Result far = hopnav_run("simulate " + body + " --density 2000 --period-hours 6 --from 0,0,900 --hop 0,0.03 --summary " + summary);
  EXPECT_EQ(far.code, 1);
  EXPECT_NE(far.err.find("--from"), std::string::npos) << far.err;
  const Result bad = hopnav_run("simulate " + body + " --density 2000 --period-hours 6 --from 0,0,101 --hop 0 --summary " + summary);
  EXPECT_EQ(bad.code, 1);
}

TEST(Cli, PreprocessWritesABodyFileThatInfoSummarizes) {
  TempDir dir;
  const std::string body = (dir / "ellipsoid.obj").string();
  ASSERT_EQ(hopnav_run("generate --kind ellipsoid --faces 2000 --out " + body).code, 0);
  const std::string out = (dir / "body.h5").string();
  const Result r = hopnav_run("preprocess " + body + " --units m --density 2000 --period-hours 5 --eigenfunctions 16 --no-cached-field --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("[6/6] parametrization"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("wrote " + out), std::string::npos) << r.err;
  const Result info = hopnav_run("info " + out + " --json");
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["kind"], "body");
  EXPECT_EQ(j["eigenfunctions"], 16);
  EXPECT_FALSE(j["cached_field"].get<bool>());
  double total = 0.0;
  for (double h : j["slope_histogram_10deg"]) total += h;
  EXPECT_NEAR(total, 1.0, 1e-12);
  const Result text = hopnav_run("info " + out);
  EXPECT_NE(text.out.find("slope (deg)"), std::string::npos) << text.out;
  // A corrupt body file is refused with its name; an open mesh is refused before any work.
  const auto junk = dir.write("junk.h5", "not hdf5");
  const Result bad = hopnav_run("info " + junk.string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("junk.h5"), std::string::npos) << bad.err;
  const auto open = dir.write("open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n");
  const Result refused = hopnav_run("preprocess " + open.string() + " --units m --density 2000 --period-hours 5 --out " + out);
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("open.obj"), std::string::npos) << refused.err;
  EXPECT_EQ(hopnav_run("info " + out + " --json").code, 0);  // the earlier file is untouched
  // A small dataset from that body (exact field: no cached tables in it), then the same again resumed.
  const std::string samples = (dir / "samples.h5").string();
  const Result sampled = hopnav_run("sample " + out + " --n 24 --chunk 8 --seed 2 --out " + samples);
  ASSERT_EQ(sampled.code, 0) << sampled.err;
  EXPECT_NE(sampled.err.find("wrote " + samples + ": 24 samples"), std::string::npos) << sampled.err;
  EXPECT_NE(sampled.err.find("no cached gravity field"), std::string::npos) << sampled.err;
  const Result again = hopnav_run("sample " + out + " --n 24 --chunk 8 --seed 2 --resume --threads 1 --out " + (dir / "again.h5").string());
  ASSERT_EQ(again.code, 0) << again.err;
  const Result not_body = hopnav_run("sample " + body + " --n 4 --out " + samples);
  EXPECT_EQ(not_body.code, 1);
  EXPECT_NE(not_body.err.find("ellipsoid.obj"), std::string::npos) << not_body.err;
}

TEST(Cli, PreprocessWithASimplifiedGravityMesh) {
  // --gravity-faces: gravity (exact model and cached tables) from a simplified copy, contact on
  // the full shape; the body file carries both and later stages use them.
  TempDir dir;
  const std::string body = (dir / "ellipsoid.obj").string();
  ASSERT_EQ(hopnav_run("generate --kind ellipsoid --faces 2000 --out " + body).code, 0);
  const std::string out = (dir / "body.h5").string();
  const Result r = hopnav_run("preprocess " + body + " --units m --density 2000 --period-hours 5 --eigenfunctions 8 --gravity-faces 500 "
                              "--field-cell-m 40 --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find(" faces (contact 2000): at 2000 points 1 m above the surface max relative g error"), std::string::npos) << r.err;
  const Result info = hopnav_run("info " + out + " --json");
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["faces"], 2000);
  const int gravity_faces = j["gravity_faces"].get<int>();  // "about N": edge collapses remove two faces each
  EXPECT_GE(gravity_faces, 490);
  EXPECT_LE(gravity_faces, 500);
  EXPECT_NE(r.err.find("cached gravity field (" + std::to_string(gravity_faces) + " faces)"), std::string::npos) << r.err;
  EXPECT_TRUE(j["cached_field"].get<bool>());
  const double max_rel = j["gravity_mesh_error"]["max_relative"].get<double>();
  EXPECT_GT(max_rel, 0.0);
  EXPECT_LT(max_rel, 0.05);
  EXPECT_NE(hopnav_run("info " + out).out.find("gravity mesh         " + std::to_string(gravity_faces) + " faces (simplified"),
            std::string::npos);
  const std::string samples = (dir / "samples.h5").string();
  const Result sampled = hopnav_run("sample " + out + " --n 16 --chunk 8 --seed 2 --out " + samples);
  ASSERT_EQ(sampled.code, 0) << sampled.err;
  EXPECT_EQ(sampled.err.find("no cached gravity field"), std::string::npos) << sampled.err;
  // A target the simplifier cannot reach is one line naming the option, and nothing is written.
  const std::string other = (dir / "other.h5").string();
  const Result bad = hopnav_run("preprocess " + body + " --units m --density 2000 --period-hours 5 --gravity-faces 2 --out " + other);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("--gravity-faces"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(other));
}
