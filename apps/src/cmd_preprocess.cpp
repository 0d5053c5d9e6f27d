// hopnav preprocess SHAPE: everything later stages need about one body, in one HDF5 file.
#include <chrono>
#include <cstdio>

#include <fmt/format.h>

#include "cli.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/repair.hpp"
#include "hopnav/surface_features/preprocess.hpp"

namespace hopnav::app {
namespace {

struct PreprocessArgs {
  std::string shape, out;
  UnitsOption units;
  ThreadsOption threads;
  double density = 0.0, G = dynamics::kGravitationalConstant, period_hours = 0.0;
  int eigenfunctions = 64;
  std::string spin_axis;
  bool repair = false, no_cached_field = false;
  double field_cell_m = -1.0;
  double max_field_error = 0.01;
  std::int64_t gravity_faces = 0;
};

std::string seconds(double s) { return fmt::format("{:.1f} s", s); }

}  // namespace

Command add_preprocess(CLI::App& root) {
  auto a = std::make_shared<PreprocessArgs>();
  CLI::App* app = root.add_subcommand("preprocess", "Prepare a body file: gravity tables, slope, roughness, spectral basis");
  app->add_option("shape", a->shape, "Shape model (a closed, outward body; see --repair)")->required();
  app->add_option("--density", a->density, "Bulk density [kg/m^3]")->check(finite_number())->required()->check(CLI::PositiveNumber);
  app->add_option("--G", a->G, "Gravitational constant [m^3 kg^-1 s^-2]")->check(finite_number())->default_val(dynamics::kGravitationalConstant)
      ->check(CLI::PositiveNumber);
  app->add_option("--period-hours", a->period_hours, "Rotation period about the spin axis [h] (0: not rotating)")->check(finite_number())->required()
      ->check(CLI::NonNegativeNumber);
  app->add_option("--spin-axis", a->spin_axis, "Spin axis x,y,z (body frame; normalized), recorded in the body file and used by "
                  "every later stage (default +z)");
  app->add_option("--eigenfunctions", a->eigenfunctions, "Laplace-Beltrami eigenfunctions to store")->default_val(64)
      ->check(CLI::Range(2, 2000));
  app->add_flag("--repair", a->repair, "Repair the shape first (weld, stitch, fill small holes, orient outward)");
  app->add_option("--field-cell-m", a->field_cell_m,
                  "Edge of the cached field's cells next to the surface [m] (default: volume-equivalent radius / 40, "
                  "max relative g error 1e-3; larger is faster to build and less accurate)")
      ->check(finite_number())->check(CLI::PositiveNumber);
  app->add_option("--gravity-faces", a->gravity_faces,
                  "Build gravity from a copy of the shape simplified to about N faces (quadric edge collapse; contact stays "
                  "on the full shape; the error it costs is measured 1 m above the surface and stored); default: the shape itself")
      ->check(CLI::PositiveNumber);
  app->add_option("--max-field-error", a->max_field_error,
                  "Fail when the cached field's largest relative g error at 3000 held-out points 0-10 cm above the surface (faces, "
                  "edges, vertices) exceeds this (0: measure only; not enforced with --gravity-faces)")
      ->check(finite_number())->check(CLI::NonNegativeNumber)->default_val(0.01);
  app->add_flag("--no-cached-field", a->no_cached_field, "Skip the cached gravity tables (later stages then use the exact model)");
  app->add_option("--out", a->out, "Body file to write (HDF5, layout in docs/formats.md)")->required();
  a->units.add_to(*app);
  a->threads.add_to(*app);
  return {app, [a] {
            require_output_folder(a->out);
            ThreadLimit limit(a->threads.threads);
            const auto start = std::chrono::steady_clock::now();
            status("[1/6] load" + std::string(a->repair ? " and repair" : ""));
            mesh::LoadedMesh loaded = mesh::load_mesh(a->shape, a->units.load_options());
            status(a->shape + ": " + loaded.units.line());
            for (const auto& note : loaded.notes) status(a->shape + ": " + note);
            mesh::TriMesh body = std::move(loaded.mesh);
            if (a->repair) {
              mesh::RepairResult result;
              try {
                result = mesh::repair_mesh(body, {});
              } catch (const InputError& e) {
                throw InputError(a->shape, e.problem());
              }
              for (const auto& change : result.changes) status("repair: " + change);
              body = std::move(result.mesh);
            }
            const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            surface_features::PreprocessOptions o;
            o.density_kg_m3 = a->density;
            o.G = a->G;
            o.period_s = a->period_hours * 3600.0;
            if (!a->spin_axis.empty()) o.spin_axis = parse_triple(a->spin_axis, "--spin-axis");
            o.eigenfunctions = a->eigenfunctions;
            o.cached_field = !a->no_cached_field;
            o.field_cell_m = a->field_cell_m;
            o.gravity_faces = a->gravity_faces;
            o.max_field_error = a->max_field_error;
            o.source_file = a->shape;
            o.units_line = loaded.units.line();
            surface_features::PreprocessedBody pre = surface_features::preprocess_body(body, o, status);
            pre.timings["load"] = load_s;
            pre.timings["total"] += load_s;
            surface_features::save_body_file(a->out, pre);
            std::string line = "wrote " + a->out + ":";
            for (const auto& [stage, s] : pre.timings) line += " " + stage + " " + seconds(s) + ";";
            status(line);
          }};
}

}  // namespace hopnav::app
