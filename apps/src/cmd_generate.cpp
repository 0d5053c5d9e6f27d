// hopnav generate: synthetic closed, outward bodies (the project's own default body).
#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/mesh/load.hpp"

namespace hopnav::app {
namespace {

struct GenerateArgs {
  std::string kind = "contact-binary";
  std::string out;
  std::int64_t faces = 20480;
  std::uint64_t seed = 1;
  double radius = 100.0;
  std::string axes = "267.5,147,104.5";
  std::string extent = "535,294,209";
  int boulders = 120;
  double roughness = 1.0;
  ThreadsOption threads;
};

}  // namespace

Command add_generate(CLI::App& root) {
  auto a = std::make_shared<GenerateArgs>();
  CLI::App* app = root.add_subcommand("generate", "Make a synthetic closed, outward body mesh (metres)");
  app->add_option("--kind", a->kind, "contact-binary (Itokawa-like, the default body), ellipsoid or sphere")
      ->default_val("contact-binary");
  app->add_option("--out", a->out, "Output mesh (.obj, .ply, .stl)")->required();
  app->add_option("--faces", a->faces, "Approximate face count (20 n^2 exactly)")->default_val(20480);
  app->add_option("--seed", a->seed, "Seed of boulders and roughness")->default_val(1);
  app->add_option("--radius", a->radius, "Sphere radius [m]")->default_val(100.0);
  app->add_option("--axes", a->axes, "Ellipsoid semi-axes a,b,c [m]")->default_val("267.5,147,104.5");
  app->add_option("--extent", a->extent, "Contact binary bounding box x,y,z [m]")->default_val("535,294,209");
  app->add_option("--boulders", a->boulders, "Contact binary: number of boulders")->default_val(120);
  app->add_option("--roughness", a->roughness, "Contact binary: RMS small-scale relief [m]")->default_val(1.0);
  a->threads.add_to(*app);
  return {app, [a] {
            mesh::GenerateOptions o;
            o.kind = mesh::parse_body_kind(a->kind);
            o.target_faces = a->faces;
            o.seed = a->seed;
            o.radius_m = a->radius;
            o.semi_axes_m = parse_triple(a->axes, "--axes");
            o.extent_m = parse_triple(a->extent, "--extent");
            o.boulders = a->boulders;
            o.roughness_m = a->roughness;
            const mesh::TriMesh body = mesh::generate_body(o);
            mesh::save_mesh(body, a->out);
            status("wrote " + a->out + " (" + a->kind + ", " + std::to_string(body.num_vertices()) +
                   " vertices, " + std::to_string(body.num_faces()) + " faces, metres)");
          }};
}

}  // namespace hopnav::app
