#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>

#include <functional>
#include <string>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/rl/scenario.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/surface_features/body.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::rl;

namespace {

/// The q8 Itokawa as a Body (1900 kg/m³, 12.1324 h about +z) and its simulator.
struct Q8Body {
  Q8Body(std::shared_ptr<const surface_features::Body> opened, const dynamics::HopOptions& hop)
      : body(std::move(opened)), mesh(body->mesh()), data(body->data()), sim(body->simulator(hop)), grid(default_action_grid(data)) {}
  std::shared_ptr<const surface_features::Body> body;
  const mesh::TriMesh& mesh;
  const surface_features::SurfaceData& data;
  std::shared_ptr<const dynamics::HopSimulator> sim;
  ActionGrid grid;
};

const Q8Body* q8() {
  static std::unique_ptr<Q8Body> s = []() -> std::unique_ptr<Q8Body> {
    const auto path = hopnav::test::shapes_dir() / "itokawa_gaskell_q8_768f.obj";
    if (!std::filesystem::exists(path)) return nullptr;
    const mesh::TriMesh m = mesh::load_mesh(path).mesh;
    surface_features::BodyParameters p;
    p.density_kg_m3 = 1900.0;
    p.G = dynamics::kGravitationalConstant;
    p.period_s = 12.1324 * 3600.0;
    const dynamics::PolyhedralGravity field(m, p.density_kg_m3, p.G);
    surface_features::SurfaceDataOptions o;
    o.spectral.count = 4;
    o.parametrize = false;
    auto body = surface_features::Body::create(p, surface_features::compute_surface_data(m, field, dynamics::Rotation::from_period(p.period_s), o));
    dynamics::HopOptions hop;
    hop.max_time_s = 3600.0;  // keeps the test short: long bound orbits time out
    return std::make_unique<Q8Body>(std::move(body), hop);
  }();
  return s.get();
}

void expect_same(const HopSamples& a, const HopSamples& b) {
  ASSERT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.end, b.end);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.psi_deg, b.psi_deg);
  EXPECT_EQ(a.speed_m_s, b.speed_m_s);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.bounces, b.bounces);
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.start_facet, b.start_facet);
  EXPECT_EQ(a.end_facet, b.end_facet);
  EXPECT_EQ(a.contact_offsets, b.contact_offsets);
  EXPECT_EQ(a.contacts, b.contacts);
}

}  // namespace

TEST(HopDataset, SameSamplesWhateverTheThreadsAndChunks) {
  const Q8Body* s = q8();
  if (!s) GTEST_SKIP() << "shape data not found";
  hopnav::test::TempDir dir;
  SampleOptions o;
  o.count = 96;
  o.seed = 5;
  o.chunk = 32;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    run_sampling(*s->sim, s->data, s->grid, o, dir / "one.h5", false, {});
  }
  run_sampling(*s->sim, s->data, s->grid, o, dir / "two.h5", false, {});
  o.chunk = 96;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "whole.h5", false, {});
  const HopSamples one = read_samples(dir / "one.h5");
  expect_same(one, read_samples(dir / "two.h5"));
  expect_same(one, read_samples(dir / "whole.h5"));
  EXPECT_FALSE(std::filesystem::exists(dir / "one.h5.parts"));
  // Sane content: actions cover the grid, starts on the surface, contacts indexed consistently.
  EXPECT_GE(one.action.minCoeff(), 0);
  EXPECT_LT(one.action.maxCoeff(), s->grid.size());
  EXPECT_EQ(one.contact_offsets.back(), one.contacts.rows());
  for (Eigen::Index i = 0; i < one.rows(); ++i) {
    EXPECT_EQ(one.contact_offsets[static_cast<std::size_t>(i) + 1] - one.contact_offsets[static_cast<std::size_t>(i)], one.bounces(i));
  }
  // Most hops end on the surface: at rest, or still moving at the one-hour cap (rl continues from there).
  EXPECT_GT((one.outcome.array() != 1).count(), one.rows() / 2);
  EXPECT_GT((one.outcome.array() == 0).count(), one.rows() / 4);
  EXPECT_GE(one.slide_m.minCoeff(), 0.0);
}

TEST(HopDataset, AnInterruptedRunResumesToTheSameFile) {
  const Q8Body* s = q8();
  if (!s) GTEST_SKIP() << "shape data not found";
  hopnav::test::TempDir dir;
  SampleOptions o;
  o.count = 80;
  o.seed = 9;
  o.chunk = 16;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "reference.h5", false, {});
  // Crash after two chunks (the progress callback throws), then leave a cut-short chunk behind.
  struct Crash {};
  EXPECT_THROW(run_sampling(*s->sim, s->data, s->grid, o, dir / "run.h5", false, {},
                            [](std::int64_t done, std::int64_t) {
                              if (done >= 32) throw Crash{};
                            }),
               Crash);
  EXPECT_FALSE(std::filesystem::exists(dir / "run.h5"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run.h5.parts" / "chunk_00000001.h5"));
  dir.write("run.h5.parts/chunk_00000003.h5", "half a chunk");
  std::int64_t resumed_from = -1;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "run.h5", true, {}, [&](std::int64_t done, std::int64_t) {
    if (resumed_from < 0) resumed_from = done;
  });
  EXPECT_EQ(resumed_from, 32);  // two finished chunks kept, the broken one redone
  expect_same(read_samples(dir / "reference.h5"), read_samples(dir / "run.h5"));
  // Chunks of another run are refused, not mixed in.
  EXPECT_THROW(run_sampling(*s->sim, s->data, s->grid, o, dir / "other.h5", false, {},
                            [](std::int64_t done, std::int64_t) {
                              if (done >= 16) throw Crash{};
                            }),
               Crash);
  o.seed = 10;
  EXPECT_THROW(run_sampling(*s->sim, s->data, s->grid, o, dir / "other.h5", true, {}), InputError);
  EXPECT_THROW((void)read_samples(dir.write("junk.h5", "x")), InputError);
}

TEST(HopDataset, FocusRegionsGiveEachStartItsShareOfTheStarts) {
  const Q8Body* s = q8();
  if (!s) GTEST_SKIP() << "shape data not found";
  const Eigen::Vector3d east(s->mesh.vertices.col(0).maxCoeff(), 0.0, 0.0), west(s->mesh.vertices.col(0).minCoeff(), 0.0, 0.0);
  // The second ball overlaps the first and is left out; the third is far.
  const std::vector<RegionWeight> balls = focus_regions(s->mesh, {east, east + Eigen::Vector3d(0.0, 50.0, 0.0), west}, {100.0, 100.0, 80.0}, 0.125);
  ASSERT_EQ(balls.size(), 2u);
  EXPECT_EQ(balls[0].centre, east);
  EXPECT_EQ(balls[1].centre, west);
  // Each ball's weighted area is 1/8 of the weighted total (faces by centroid).
  Eigen::MatrixX3d n;
  Eigen::VectorXd area;
  mesh::face_normals_and_areas(s->mesh, n, area);
  auto centroid = [&](Eigen::Index f) { return mesh::face_centroid(s->mesh, f); };
  // The share of the weighted area in each ball (disjoint balls).
  auto shares = [&](const std::vector<RegionWeight>& b) {
    double total = 0.0;
    std::vector<double> in(b.size(), 0.0);
    for (Eigen::Index f = 0; f < s->mesh.num_faces(); ++f) {
      double w = area(f);
      for (std::size_t k = 0; k < b.size(); ++k) {
        if ((centroid(f) - b[k].centre).norm() <= b[k].radius_m) {
          w *= b[k].weight;
          in[k] += w;
        }
      }
      total += w;
    }
    for (double& x : in) x /= total;
    return in;
  };
  EXPECT_GT(balls[0].weight, 1.0);
  EXPECT_NEAR(shares(balls)[0], 0.125, 1e-12);
  EXPECT_NEAR(shares(balls)[1], 0.125, 1e-12);
  {
    // A ball that already holds more than its share stays at weight 1, and the other still gets its share.
    const double length = s->mesh.vertices.col(0).maxCoeff() - s->mesh.vertices.col(0).minCoeff();
    const std::vector<RegionWeight> b = focus_regions(s->mesh, {east, west}, {0.45 * length, 80.0}, 0.125);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_EQ(b[0].weight, 1.0);
    EXPECT_GT(shares(b)[0], 0.125);
    EXPECT_GT(b[1].weight, 1.0);
    EXPECT_NEAR(shares(b)[1], 0.125, 1e-12);
  }
  EXPECT_TRUE(focus_regions(s->mesh, {east}, {100.0}, 0.0).empty());
  // A ball that already holds more than its share (the whole body) is not weighted down.
  const std::vector<RegionWeight> all = focus_regions(s->mesh, {east}, {1e5}, 0.125);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].weight, 1.0);
  EXPECT_THROW((void)focus_regions(s->mesh, {east, west}, {100.0, 80.0}, 0.5), InputError);
  EXPECT_THROW((void)focus_regions(s->mesh, {east}, {-1.0}, 0.1), InputError);
  EXPECT_THROW((void)focus_regions(s->mesh, {east}, {100.0, 1.0}, 0.1), InputError);
  // Sampled with them, about one start in eight lies in each ball.
  hopnav::test::TempDir dir;
  SampleOptions o;
  o.count = 400;
  o.chunk = 400;
  o.regions = balls;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "focus.h5", false, {});
  const HopSamples r = read_samples(dir / "focus.h5");
  for (std::size_t k = 0; k < 2; ++k) {
    int count = 0;
    for (Eigen::Index i = 0; i < r.rows(); ++i) count += (centroid(r.start_facet(i)) - balls[k].centre).norm() <= balls[k].radius_m ? 1 : 0;
    // Binomial(400, 1/8): 50 ± 6.6; these bounds are 4 standard deviations.
    EXPECT_GT(count, 23) << k;
    EXPECT_LT(count, 77) << k;
  }
}

TEST(HopDataset, ScenarioFocusBallsLieAtTheStartsAndAtTheGoals) {
  const Q8Body* s = q8();
  if (!s) GTEST_SKIP() << "shape data not found";
  const Eigen::Vector3d east(s->mesh.vertices.col(0).maxCoeff(), 0.0, 0.0), west(s->mesh.vertices.col(0).minCoeff(), 0.0, 0.0);
  Scenario a;
  a.start = east;
  a.goals.push_back({west, 30.0});
  Scenario b = a;  // the same start and goal: focused once
  Scenario none;   // no goal: skipped
  none.start = west;
  const std::vector<RegionWeight> both = focus_regions(s->mesh, std::vector<Scenario>{a, b, none}, 0.125);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0].centre, east);
  EXPECT_EQ(both[1].centre, west);
  for (const RegionWeight& r : both) {
    EXPECT_DOUBLE_EQ(r.radius_m, 90.0);  // 3 goal radii
    EXPECT_GT(r.weight, 1.0);
  }
  const std::vector<RegionWeight> starts = focus_regions(s->mesh, std::vector<Scenario>{a, b}, 0.125, FocusSites::starts);
  ASSERT_EQ(starts.size(), 1u);
  EXPECT_EQ(starts[0].centre, east);
  // A goal on its start's ball is focused by it.
  a.goals.front().centre = east + Eigen::Vector3d(0.0, 0.0, 10.0);
  EXPECT_EQ(focus_regions(s->mesh, std::vector<Scenario>{a}, 0.125).size(), 1u);
  EXPECT_EQ(parse_focus_sites(focus_sites_name(FocusSites::starts)), FocusSites::starts);
  EXPECT_EQ(parse_focus_sites(focus_sites_name(FocusSites::starts_and_goals)), FocusSites::starts_and_goals);
  EXPECT_THROW((void)parse_focus_sites("goals"), InputError);
}

TEST(HopDataset, RegionWeightsAndFlatBiasShapeTheStartStates) {
  const Q8Body* s = q8();
  if (!s) GTEST_SKIP() << "shape data not found";
  hopnav::test::TempDir dir;
  SampleOptions o;
  o.count = 64;
  o.chunk = 64;
  // No starts within 150 m of the +x tip.
  const Eigen::Vector3d tip(s->mesh.vertices.col(0).maxCoeff(), 0.0, 0.0);
  o.regions.push_back({tip, 150.0, 0.0});
  run_sampling(*s->sim, s->data, s->grid, o, dir / "regions.h5", false, {});
  const HopSamples r = read_samples(dir / "regions.h5");
  for (Eigen::Index i = 0; i < r.rows(); ++i) EXPECT_GT((r.start.row(i).transpose() - tip).norm(), 140.0) << i;
  o.regions.clear();
  o.regions.push_back({tip, 1e4, 0.0});
  EXPECT_THROW(run_sampling(*s->sim, s->data, s->grid, o, dir / "none.h5", false, {}), InputError);
  // A strong flat bias lowers the mean start slope.
  o.regions.clear();
  o.count = 200;
  o.chunk = 200;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "plain.h5", false, {});
  o.flat_bias_deg = 3.0;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "flat.h5", false, {});
  auto mean_slope = [&](const HopSamples& h) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < h.rows(); ++i) {
      const auto f = h.start_facet(i);
      sum += (s->data.slope.slope_deg(s->mesh.faces(f, 0)) + s->data.slope.slope_deg(s->mesh.faces(f, 1)) +
              s->data.slope.slope_deg(s->mesh.faces(f, 2))) / 3.0;
    }
    return sum / static_cast<double>(h.rows());
  };
  const double plain = mean_slope(read_samples(dir / "plain.h5")), flat = mean_slope(read_samples(dir / "flat.h5"));
  std::printf("mean start slope: area-uniform %.1f deg, flat bias 3 deg %.1f deg\n", plain, flat);
  EXPECT_LT(flat, plain - 2.0);
}

TEST(HopDataset, FilesOfTheOldPhysicsAreRefusedNamingWhatToRerun) {
  // Version 1 sample and policy files were flown without friction, sliding or GM uncertainty.
  const test::TempDir dir;
  {
    core::H5File f(dir / "old_samples.h5", core::H5File::Mode::create);
    core::stamp_format(f, core::FileFormat{"hopnav-hop-samples", 1, "sample file", ""});
    core::H5File g(dir / "old_policy.h5", core::H5File::Mode::create);
    core::stamp_format(g, core::FileFormat{"hopnav-policy", 1, "policy file", ""});
  }
  const auto problem = test::problem_of;
  EXPECT_EQ(problem([&] { (void)read_sample_info(dir / "old_samples.h5"); }),
            "unsupported sample-file version 1 (this hopnav reads 2) (re-run hopnav sample)");
  EXPECT_EQ(problem([&] { (void)read_samples(dir / "old_samples.h5"); }),
            "unsupported sample-file version 1 (this hopnav reads 2) (re-run hopnav sample)");
  EXPECT_EQ(problem([&] { (void)load_policy_file(dir / "old_policy.h5"); }),
            "unsupported policy-file version 1 (this hopnav reads 5) (re-run hopnav train)");
}

TEST(HopDataset, TheSampleFileRecordsTheHopPhysicsItWasFlownWith) {
  const Q8Body* s = q8();
  const test::TempDir dir;
  SampleOptions o;
  o.count = 8;
  o.chunk = 8;
  run_sampling(*s->sim, s->data, s->grid, o, dir / "s.h5", false, {});
  const SampleFileInfo info = read_sample_info(dir / "s.h5");
  EXPECT_EQ(info.hop_physics, dynamics::describe(s->sim->options()));
  EXPECT_EQ(dynamics::describe(dynamics::parse_hop_options(info.hop_physics, "s.h5")), info.hop_physics);
}
