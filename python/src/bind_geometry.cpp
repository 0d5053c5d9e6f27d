// Meshes, exact and cached gravity, body files and feature maps, as numpy arrays (float64 rows
// (n, 3) in metres, body frame; faces int32 (m, 3), 0-based, counter-clockwise from outside).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/gravity_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/repair.hpp"
#include "hopnav/mesh/validate.hpp"
#include "hopnav/surface_features/body_file.hpp"
#include "hopnav/surface_features/preprocess.hpp"

namespace py = pybind11;

namespace hopnav::python {
namespace {

using ConstPoints = Eigen::Ref<const Points3>;
using IntRows = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

mesh::TriMesh make_mesh(const ConstPoints& vertices, const Eigen::Ref<const IntRows>& faces) {
  mesh::TriMesh m;
  m.vertices = vertices;
  m.faces.resize(faces.rows(), 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const std::int64_t v = faces(f, c);
      if (v < 0 || v >= vertices.rows()) {
        throw InputError("faces", "row " + std::to_string(f) + " indexes vertex " + std::to_string(v) + " of " + std::to_string(vertices.rows()));
      }
      m.faces(f, c) = static_cast<std::int32_t>(v);
    }
  }
  return m;
}

mesh::Units units_of(const std::string& text) { return mesh::parse_units(text); }

py::dict report_dict(const mesh::MeshReport& r) {
  py::dict d;
  d["vertices"] = r.vertices;
  d["faces"] = r.faces;
  d["unused_vertices"] = r.unused_vertices;
  d["non_finite_vertices"] = r.non_finite_vertices;
  d["boundary_edges"] = r.boundary_edges;
  d["non_manifold_edges"] = r.non_manifold_edges;
  d["non_manifold_vertices"] = r.non_manifold_vertices;
  d["inconsistent_edges"] = r.inconsistent_edges;
  d["degenerate_faces"] = r.degenerate_faces;
  d["components"] = r.components;
  d["self_intersections"] = r.self_intersections;
  d["signed_volume_m3"] = r.signed_volume_m3;
  d["closed"] = r.closed();
  d["manifold"] = r.manifold();
  d["outward"] = r.outward();
  d["problems"] = r.problems();
  d["usable"] = r.usable();
  return d;
}

std::vector<surface_features::Site> sites_of(const py::object& sites) {
  std::vector<surface_features::Site> out;
  if (sites.is_none()) return out;
  if (py::isinstance<rl::Scenario>(sites)) return sites.cast<const rl::Scenario&>().sites();
  for (const py::handle item : sites) {
    const auto pair = item.cast<std::pair<Eigen::Vector3d, double>>();
    out.push_back({pair.first, pair.second});
  }
  return out;
}

}  // namespace

void bind_geometry(py::module_& m) {
  m.def(
      "load_mesh",
      [](const std::string& path, const std::string& units) {
        mesh::LoadOptions o;
        o.units = units_of(units);
        mesh::LoadedMesh loaded = [&] {
          py::gil_scoped_release release;
          return mesh::load_mesh(path, o);
        }();
        py::dict info;
        info["format"] = loaded.format;
        info["units"] = loaded.units.line();
        info["notes"] = loaded.notes;
        return py::make_tuple(std::move(loaded.mesh.vertices), std::move(loaded.mesh.faces), info);
      },
      py::arg("path"), py::arg("units") = "auto",
      "Loads a shape model (OBJ, PLY, STL, OFF, glTF, PDS .tab, plate, TetGen, ICQ, ...) as (V, F, info): V (n, 3) float64 in\n"
      "metres (the file's units: 'km', 'm' or 'auto', the PDS convention, converted), F (m, 3) int32 0-based; info says the\n"
      "format and the unit assumed. Unused vertices are dropped and exact duplicates welded. Raises InputError naming the file.");
  m.def(
      "save_mesh",
      [](const std::string& path, const ConstPoints& v, const Eigen::Ref<const IntRows>& f) { mesh::save_mesh(make_mesh(v, f), path); },
      py::arg("path"), py::arg("vertices"), py::arg("faces"), "Writes a mesh [m] atomically as obj, ply or stl (by extension).");
  m.def(
      "validate_mesh",
      [](const ConstPoints& v, const Eigen::Ref<const IntRows>& f, bool self_intersections) {
        const mesh::TriMesh mm = make_mesh(v, f);
        mesh::ValidationOptions o;
        o.check_self_intersections = self_intersections;
        const mesh::MeshReport r = [&] {
          py::gil_scoped_release release;
          return mesh::validate_mesh(mm, o);
        }();
        return report_dict(r);
      },
      py::arg("vertices"), py::arg("faces"), py::arg("self_intersections") = true,
      "Structural checks (hopnav info's): counts of boundary, non-manifold and inconsistent edges, degenerate faces,\n"
      "components, self-intersections, the signed volume [m^3], and 'problems' (empty when usable as a body).");
  m.def(
      "repair_mesh",
      [](const ConstPoints& v, const Eigen::Ref<const IntRows>& f) {
        const mesh::TriMesh mm = make_mesh(v, f);
        mesh::RepairResult r = [&] {
          py::gil_scoped_release release;
          return mesh::repair_mesh(mm);
        }();
        return py::make_tuple(std::move(r.mesh.vertices), std::move(r.mesh.faces), r.changes);
      },
      py::arg("vertices"), py::arg("faces"),
      "Repairs a mesh (CGAL: weld, stitch, drop degenerate faces and small components, fill holes, orient outward) and\n"
      "returns (V, F, changes), one line per change made.");

  py::class_<dynamics::PolyhedralGravity, std::shared_ptr<dynamics::PolyhedralGravity>>(m, "PolyhedralGravity",
                                                                                      "Exact gravity of a constant-density polyhedron (Werner & Scheeres 1997).")
      .def(py::init([](const ConstPoints& v, const Eigen::Ref<const IntRows>& f, double density, double G) {
             const mesh::TriMesh mm = make_mesh(v, f);
             py::gil_scoped_release release;
             return std::make_shared<dynamics::PolyhedralGravity>(mm, density, G);
           }),
           py::arg("vertices"), py::arg("faces"), py::arg("density"), py::arg("G") = dynamics::kGravitationalConstant,
           "A closed, outward mesh [m], bulk density [kg/m^3], G [m^3 kg^-1 s^-2] (CODATA 2018 by default).")
      .def(
          "evaluate",
          [](const dynamics::PolyhedralGravity& g, const ConstPoints& points) {
            Eigen::VectorXd u, lap;
            Points3 acc;
            {
              py::gil_scoped_release release;
              g.evaluate_batch(points, u, acc, &lap);
            }
            return py::make_tuple(std::move(u), std::move(acc), std::move(lap));
          },
          py::arg("points"),
          "(U, g, laplacian) at (n, 3) points [m, body frame]: U > 0 [m^2/s^2], g = grad U [m/s^2] (n, 3), the Laplacian\n"
          "[1/s^2]; in parallel, the same kernel and values as `hopnav gravity --points`.")
      .def_property_readonly("mass", &dynamics::PolyhedralGravity::mass, "[kg]")
      .def_property_readonly("volume", &dynamics::PolyhedralGravity::volume, "[m^3]")
      .def_property_readonly("gm", &dynamics::PolyhedralGravity::gm, "[m^3/s^2]")
      .def_property_readonly("centroid", [](const dynamics::PolyhedralGravity& g) { return Eigen::Vector3d(g.centroid()); }, "[m]")
      .def_property_readonly_static("kernel", [](const py::object&) { return std::string(dynamics::PolyhedralGravity::kernel_name()); });

  py::class_<BodyHandle>(m, "Body", "A body file from `hopnav preprocess`: shape, physics, surface fields, gravity.")
      .def(py::init([](const std::string& path, bool cached_field) {
             surface_features::BodyOpenOptions o;
             o.cached_field = cached_field;
             py::gil_scoped_release release;
             return BodyHandle{surface_features::Body::open(path, o)};
           }),
           py::arg("path"), py::arg("cached_field") = true,
           "Opens a body file (InputError naming it when missing or corrupt). cached_field=False: every gravity query and\n"
           "hop uses the exact model.")
      .def_property_readonly("path", [](const BodyHandle& b) { return b.body->path().string(); })
      .def_property_readonly(
          "vertices", [](const BodyHandle& b) -> const Points3& { return b.body->mesh().vertices; }, py::return_value_policy::reference_internal,
          "(n, 3) [m, body frame], read-only view")
      .def_property_readonly(
          "faces", [](const BodyHandle& b) -> const mesh::Faces& { return b.body->mesh().faces; }, py::return_value_policy::reference_internal,
          "(m, 3) int32, read-only view")
      .def_property_readonly("density", [](const BodyHandle& b) { return b.body->parameters().density_kg_m3; }, "[kg/m^3]")
      .def_property_readonly("G", [](const BodyHandle& b) { return b.body->parameters().G; }, "[m^3 kg^-1 s^-2]")
      .def_property_readonly("period_s", [](const BodyHandle& b) { return b.body->parameters().period_s; }, "rotation period [s] (0: none)")
      .def_property_readonly("spin_axis", [](const BodyHandle& b) { return Eigen::Vector3d(b.body->parameters().spin_axis); }, "body frame, unit")
      .def_property_readonly("source_file", [](const BodyHandle& b) { return b.body->parameters().source_file; })
      .def_property_readonly("physics", [](const BodyHandle& b) { return surface_features::body_physics(b.body->parameters()); },
                             "the one-line physics record datasets and policies carry")
      .def_property_readonly("has_cached_field", [](const BodyHandle& b) { return b.body->file().has_cached_field; })
      .def(
          "fields",
          [](const BodyHandle& b) {
            const surface_features::SurfaceData& d = b.body->data();
            // The arrays' base: a capsule sharing the body, so that the views outlive the Body object.
            py::capsule owner(new std::shared_ptr<const surface_features::Body>(b.body),
                              [](void* p) { delete static_cast<std::shared_ptr<const surface_features::Body>*>(p); });
            auto view = [&](const auto& matrix) { return py::cast(matrix, py::return_value_policy::reference_internal, owner); };
            py::dict f;
            f["normal"] = view(d.slope.normal);
            f["g_eff"] = view(d.slope.g_eff);
            f["geopotential"] = view(d.slope.geopotential);
            f["slope_deg"] = view(d.slope.slope_deg);
            f["scales_m"] = d.scales_m;
            f["slope_multiscale_deg"] = view(d.slope_multiscale_deg);
            f["roughness_normal_spread_deg"] = view(d.roughness.normal_spread_deg);
            f["roughness_plane_residual"] = view(d.roughness.plane_residual);
            f["eigenvalues"] = view(d.spectral.eigenvalues);
            f["eigenfunctions"] = view(d.spectral.eigenfunctions);
            f["uv"] = view(d.uv);
            return f;
          },
          "Every per-vertex surface field as a read-only view: normal (n, 3), g_eff [m/s^2] (n, 3), geopotential U_eff\n"
          "[m^2/s^2], slope_deg, scales_m, slope_multiscale_deg and roughness_* (n, scales), eigenvalues [1/m^2] and\n"
          "eigenfunctions (n, k) of the Laplace-Beltrami operator, uv (n, 2) of the parametrization (empty if none).")
      .def(
          "gravity",
          [](const BodyHandle& b, const ConstPoints& points, bool cached) {
            Eigen::VectorXd u;
            Points3 acc;
            {
              py::gil_scoped_release release;
              const dynamics::GravityField& field = cached ? b.body->field() : static_cast<const dynamics::GravityField&>(b.body->exact_field());
              dynamics::field_batch(field, points, u, acc);
            }
            return py::make_tuple(std::move(u), std::move(acc));
          },
          py::arg("points"), py::arg("cached") = true,
          "(U, g) at (n, 3) points [m, body frame] from the body's cached field (the exact model where the file has none,\n"
          "or with cached=False), in parallel; U > 0 [m^2/s^2], g [m/s^2] (n, 3).")
      .def(
          "exact_gravity",
          [](const BodyHandle& b) {
            // Sharing the body's ownership; Python reaches only PolyhedralGravity's const members.
            return std::shared_ptr<dynamics::PolyhedralGravity>(b.body, const_cast<dynamics::PolyhedralGravity*>(&b.body->exact_field()));
          },
          "The body's exact model (PolyhedralGravity; it keeps the body open).")
      .def(
          "feature_map",
          [](const BodyHandle& b, const std::string& spec, const py::object& sites) {
            const auto s = sites_of(sites);
            py::gil_scoped_release release;
            return FeatureMapHandle{std::make_shared<const surface_features::FeatureMap>(spec, b.body, s)};
          },
          py::arg("spec"), py::arg("sites") = py::none(),
          "The feature map phi(s) of a spec (docs/learning.md) on this body; sites: a Scenario or [(centre [m], radius [m]), ...].");

  py::class_<FeatureMapHandle>(m, "FeatureMap", "Features phi(s) of rest states.")
      .def(
          "evaluate",
          [](const FeatureMapHandle& f, const ConstPoints& states) {
            const Points3 s = states;
            py::gil_scoped_release release;
            return f.map->evaluate(s);
          },
          py::arg("states"), "(N, size) features of (N, 3) states [m, body frame] (in parallel).")
      .def_property_readonly("names", [](const FeatureMapHandle& f) { return f.map->names(); })
      .def_property_readonly("spec", [](const FeatureMapHandle& f) { return f.map->spec(); })
      .def("__len__", [](const FeatureMapHandle& f) { return static_cast<std::size_t>(f.map->size()); });

  m.def(
      "preprocess",
      [](const ConstPoints& v, const Eigen::Ref<const IntRows>& f, const std::string& out, double density, double period_hours,
         const Eigen::Vector3d& spin_axis, int eigenfunctions, bool cached_field, std::int64_t gravity_faces, double G, const std::string& source) {
        const mesh::TriMesh shape = make_mesh(v, f);
        surface_features::PreprocessOptions o;
        o.density_kg_m3 = density;
        o.period_s = period_hours * 3600.0;
        o.spin_axis = spin_axis;
        o.eigenfunctions = eigenfunctions;
        o.cached_field = cached_field;
        o.gravity_faces = gravity_faces;
        o.G = G;
        o.source_file = source;
        o.units_line = "units: m (arrays from Python)";
        py::gil_scoped_release release;
        surface_features::save_body_file(out, surface_features::preprocess_body(shape, o));
      },
      py::arg("vertices"), py::arg("faces"), py::arg("out"), py::arg("density"), py::arg("period_hours") = 0.0,
      py::arg("spin_axis") = Eigen::Vector3d::UnitZ(), py::arg("eigenfunctions") = 64, py::arg("cached_field") = true,
      py::arg("gravity_faces") = 0, py::arg("G") = dynamics::kGravitationalConstant, py::arg("source") = "",
      "`hopnav preprocess` on a mesh [m]: density [kg/m^3], rotation period [h] about spin_axis (body frame), the surface\n"
      "fields, the Laplace-Beltrami basis and the cached gravity field, written to the body file `out` atomically.\n"
      "`source` names the shape file (scenarios written for a shape check it).");
}

}  // namespace hopnav::python
