// Rendering and texture baking at figure sizes: one 800×600 frame of a body (primary rays,
// per-vertex colours; with shadow rays as a variant) and a 2048² value-map texture. The body is
// the Itokawa 49k model when the shape data are present, else a 49k-face contact binary.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/viz/render.hpp"
#include "hopnav/surface_features/parametrization.hpp"
#include "hopnav/surface_features/texture_bake.hpp"

namespace {

const hopnav::mesh::TriMesh& body() {
  static const hopnav::mesh::TriMesh m = [] {
    const std::filesystem::path ply = std::filesystem::path(HOPNAV_SHAPES_DIR) / "itokawa_gaskell64q_49152f.ply";
    if (std::filesystem::exists(ply)) return hopnav::mesh::load_mesh(ply, {hopnav::mesh::Units::km}).mesh;
    hopnav::mesh::GenerateOptions o;
    o.target_faces = 49152;
    return hopnav::mesh::generate_body(o);
  }();
  return m;
}

void BM_Render(benchmark::State& state) {
  const hopnav::raycast::Scene scene(body());
  Eigen::MatrixX3f colour(body().num_vertices(), 3);
  for (Eigen::Index i = 0; i < colour.rows(); ++i) {
    colour.row(i) = hopnav::viz::colour_at(hopnav::viz::Colormap::viridis, static_cast<double>(i % 1000) / 1000.0).transpose();
  }
  const Eigen::Vector3d centre = 0.5 * (body().vertices.colwise().minCoeff() + body().vertices.colwise().maxCoeff()).transpose();
  const double radius = (body().vertices.rowwise() - centre.transpose()).rowwise().norm().maxCoeff();
  const auto camera = hopnav::viz::orbit_camera(centre, radius, 45.0, 25.0);
  hopnav::viz::RenderOptions o;
  o.width = 800;
  o.height = 600;
  if (state.range(0) == 1) {
    o.light_direction = Eigen::Vector3d(1.0, 0.5, 0.8);
    o.shadows = true;
  }
  for (auto _ : state) benchmark::DoNotOptimize(hopnav::viz::render(scene, camera, colour, {}, o).image.rgb.data());
  state.counters["Mpixel_per_s"] = benchmark::Counter(0.48, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Render)->Arg(0)->Arg(1)->ArgNames({"shadows"})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BakeTexture(benchmark::State& state) {
  static const hopnav::surface_features::Parametrization p = hopnav::surface_features::parametrize(body());
  const Eigen::VectorXd field = body().vertices.col(0);
  const int size = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const auto texels = hopnav::surface_features::bake_field(body(), p.corner_uv, field, size, size);
    benchmark::DoNotOptimize(hopnav::surface_features::colour_texels(texels, hopnav::viz::Colormap::viridis, {-300.0, 300.0}).rgb.data());
  }
}
BENCHMARK(BM_BakeTexture)->Arg(2048)->ArgNames({"size"})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
