// hopnav export BODY: value maps and fields on the surface (glTF, OBJ, PLY) and the onboard
// policy table (CSV, HDF5, C header).
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>
#include <tuple>

#include "body_context.hpp"
#include "cli.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/textured_export.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/rl/figures.hpp"
#include "hopnav/rl/onboard_table.hpp"
#include "hopnav/rl/value_maps.hpp"
#include "hopnav/surface_features/texture_bake.hpp"

namespace hopnav::app {
namespace {

struct ExportArgs {
  std::string body, policy, out, field, colormap = "viridis", range, prefix = "hopnav", sites, paths, title;
  int texture_size = 2048;
  std::int64_t page_faces = 200000;
  ThreadsOption threads;
};

}  // namespace

Command add_export(CLI::App& root) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* app = root.add_subcommand("export",
                                      "Write value maps and surface fields (.glb, .obj, .ply, an interactive .html page) or the onboard policy table (.csv, .h5, .h)");
  app->add_option("body", a->body, "Body file from hopnav preprocess")->required();
  app->add_option("--policy", a->policy, "Policy file from hopnav train (needed for value, time and action fields and for tables)");
  app->add_option("--out", a->out,
                  "Output: .glb (texture embedded) or .obj (+ .mtl + .png) textured with --field; .ply with every field per vertex; "
                  ".html: a self-contained interactive page (three.js) with every field; .csv, .h5 or .h: the per-facet onboard table")
      ->required();
  app->add_option("--field", a->field, std::string("Field baked into the texture: ") + rl::display_field_keys() +
                                           " (default: value with a policy, else geopotential)");
  app->add_option("--colormap", a->colormap, "viridis or turbo")->default_val("viridis")->check(CLI::IsMember({"viridis", "turbo"}));
  app->add_option("--range", a->range, "Colour range lo,hi in the field's display unit (default: see docs/formats.md)");
  app->add_option("--texture-size", a->texture_size, "Texture width and height [px]")->default_val(2048)->check(CLI::Range(16, 16384));
  app->add_option("--prefix", a->prefix, "Identifier prefix in the C header")->default_val("hopnav");
  app->add_option("--sites", a->sites, ".html: draw this scenario's goal, hazard and start rings (FILE.toml:NAME)");
  app->add_option("--paths", a->paths, ".html: hop paths to draw, CSV run,t,x,y,z from hopnav simulate --out");
  app->add_option("--page-faces", a->page_faces, ".html: bodies with more faces are simplified to about this many for the page (0: never)")
      ->default_val(200000)
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{100000000}));
  app->add_option("--title", a->title, ".html: the page's title (default: the body file and scenario)");
  a->threads.add_to(*app);
  return {app, [a] {
            const std::string ext = core::lower_extension(a->out);
            const bool mesh_out = ext == "glb" || ext == "obj" || ext == "ply" || ext == "html", table_out = ext == "csv" || ext == "h5" || ext == "h";
            if (!mesh_out && !table_out) throw InputError(a->out, "unknown output type (.glb, .obj, .ply, .html, .csv, .h5 or .h)");
            if (ext != "html" && (!a->sites.empty() || !a->paths.empty())) throw InputError("--sites", "--sites and --paths are for .html pages");
            if (table_out && a->policy.empty()) throw InputError("--policy", "the onboard table needs a policy file");
            require_output_folder(a->out);
            ThreadLimit limit(a->threads.threads);
            const auto body = surface_features::Body::open(a->body, {.cached_field = false});
            const surface_features::SurfaceData& data = body->data();
            std::unique_ptr<rl::PolicyFile> policy;
            if (!a->policy.empty()) {
              policy = std::make_unique<rl::PolicyFile>(rl::load_policy_file(a->policy));
              rl::check_policy_body(*policy, a->policy, body->file(), a->body);
            }
            if (table_out) {
              const rl::OnboardTable table = rl::onboard_table(*policy, data.mesh);
              if (ext == "csv") rl::write_onboard_csv(table, a->out);
              if (ext == "h5") rl::write_onboard_hdf5(table, a->out);
              if (ext == "h") {
                const rl::HeaderSize size = rl::write_onboard_header(table, a->out, a->prefix);
                status(fmt::format("C header tables: {} bytes ({:.1f} KiB) for {} facets; centroids rounded by at most {:.3g} m",
                                   size.table_bytes, static_cast<double>(size.table_bytes) / 1024.0, table.centroid_m.rows(), size.quantization_m));
              }
              status(fmt::format("{}: onboard table of scenario {}, {} facets, {} actions", a->out, table.scenario, table.centroid_m.rows(),
                                 table.grid.size()));
              return;
            }
            std::shared_ptr<const surface_features::FeatureMap> features;
            if (policy) features = rl::policy_feature_map(*policy, a->policy, body);
            const mesh::VertexFieldTable fields = rl::vertex_fields(data, features.get(), policy.get());
            if (ext == "html") {
              std::vector<viz::SurfaceRing> rings;
              std::string scenario_name;
              if (!a->sites.empty()) {
                const rl::Scenario scenario = rl::load_scenario(a->sites);
                Eigen::Vector3d centre;
                double radius = 0.0;
                rl::bounding_sphere(data.mesh, centre, radius);
                rings = rl::scenario_rings(scenario, radius);
                scenario_name = scenario.name;
              }
              const std::vector<Points3> paths = a->paths.empty() ? std::vector<Points3>{} : rl::load_paths_csv(a->paths);
              viz::PageOptions o;
              o.max_faces = a->page_faces;
              o.colormap = *viz::parse_colormap(a->colormap);
              o.title = !a->title.empty() ? a->title
                                          : "hopnav: " + std::filesystem::path(a->body).filename().string() +
                                                (policy ? ", policy " + std::filesystem::path(a->policy).filename().string() + " (" + policy->scenario + ")" : "") +
                                                (scenario_name.empty() || (policy && scenario_name == policy->scenario) ? "" : ", sites of " + scenario_name);
              const std::vector<viz::PageField> shown = rl::page_fields(fields, policy.get());
              const viz::PageStats st = viz::write_value_map_page(a->out, data.mesh, shown, rings, paths, o);
              status(fmt::format("{}: {} faces{}, {} fields, {} rings, {} paths; {:.1f} MB (three.js inlined, opens from file:// with no network)", a->out,
                                 st.faces, st.simplified ? fmt::format(" (simplified from {})", st.source_faces) : "", shown.size(),
                                 rings.size(), paths.size(), static_cast<double>(st.bytes) / 1e6));
              return;
            }
            if (ext == "ply") {
              mesh::save_ply_with_fields(data.mesh, fields, a->out);
              std::string names;
              for (const auto& n : fields.names) names += (names.empty() ? "" : ", ") + n;
              status(fmt::format("{}: {} vertices, {} faces; per-vertex float fields: {}", a->out, data.mesh.num_vertices(), data.mesh.num_faces(), names));
              return;
            }
            if (data.parametrization.corner_uv.rows() != 3 * data.mesh.num_faces()) {
              throw InputError(a->body, "has no uv atlas for a textured export (rerun hopnav preprocess)");
            }
            const std::string key = !a->field.empty() ? a->field : policy ? "value" : "geopotential";
            rl::DisplayField field = rl::display_field(fields, key, policy.get());
            if (!a->range.empty()) std::tie(field.range.lo, field.range.hi) = parse_range(a->range, "--range");
            const auto map = *viz::parse_colormap(a->colormap);
            const surface_features::Texels texels =
                surface_features::bake_field(data.mesh, data.parametrization.corner_uv, field.values, a->texture_size, a->texture_size);
            const std::string png = viz::encode_png(surface_features::colour_texels(texels, map, field.range));
            const auto written = mesh::save_textured_mesh(data.mesh, data.parametrization.corner_uv, png, a->out);
            status(fmt::format("texture: {} ({}), {} over [{:.6g}, {:.6g}], {}x{} px", key, field.label, a->colormap, field.range.lo,
                               field.range.hi, a->texture_size, a->texture_size));
            for (const auto& w : written) status("wrote " + w.string());
          }};
}

}  // namespace hopnav::app
