#include "hopnav/surface_features/body.hpp"

#include <utility>

#include "hopnav/core/error.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/surface_features/geodesics.hpp"

namespace hopnav::surface_features {

std::shared_ptr<const Body> Body::open(const std::filesystem::path& path, const BodyOpenOptions& options) {
  BodyFile file = load_body_file(path);
  const BodyParameters& p = file.parameters;
  auto exact = std::make_shared<const dynamics::PolyhedralGravity>(file.gravity_mesh(), p.density_kg_m3, p.G);
  auto body = std::const_pointer_cast<Body>(create(std::move(file), std::move(exact)));
  body->path_ = path;
  body->use_cached_ = options.cached_field;
  return body;
}

std::shared_ptr<const Body> Body::create(BodyFile file, std::shared_ptr<const dynamics::PolyhedralGravity> exact,
                                         std::unique_ptr<const dynamics::CachedField> cached,
                                         std::shared_ptr<const raycast::Scene> scene) {
  if (!exact) throw Error("Body::create: an exact gravity model is required");
  if (scene && scene->mesh().num_faces() != file.data.mesh.num_faces()) throw Error("Body::create: the scene is not of the body's mesh");
  std::shared_ptr<Body> body(new Body());  // the constructor is private: no make_shared
  body->file_ = std::move(file);
  body->exact_ = std::move(exact);
  body->cached_ = std::move(cached);
  body->scene_ = std::move(scene);
  return body;
}

std::shared_ptr<const Body> Body::create(const BodyParameters& parameters, SurfaceData data) {
  BodyFile file;
  file.parameters = parameters;
  file.data = std::move(data);
  auto exact = std::make_shared<const dynamics::PolyhedralGravity>(file.data.mesh, parameters.density_kg_m3, parameters.G);
  return create(std::move(file), std::move(exact));
}

std::shared_ptr<const Body> Body::from_shape(mesh::TriMesh shape, const BodyParameters& parameters) {
  SurfaceData data;
  data.mesh = std::move(shape);
  return create(parameters, std::move(data));
}

std::shared_ptr<const Body> Body::with_cached_field(const dynamics::CachedFieldOptions& options) const {
  if (file_.gravity) throw Error("Body::with_cached_field: a body with a separate gravity mesh gets its cached field from preprocess");
  const std::shared_ptr<const raycast::Scene> shared = scene();
  auto cached = std::make_unique<const dynamics::CachedField>(*exact_, options, nullptr, shared.get());
  auto body = std::const_pointer_cast<Body>(create(file_, exact_, std::move(cached), shared));
  body->path_ = path_;
  return body;
}

struct Body::Geodesics {
  GeodesicSolver solver;
  std::map<std::int32_t, Eigen::VectorXd> from;
};

Body::~Body() = default;

Eigen::VectorXd Body::geodesic_distances_from(std::int32_t source) const {
  if (source < 0 || source >= file_.data.mesh.num_vertices()) throw Error("Body::geodesic_distances_from: no such vertex");
  const std::lock_guard lock(geodesics_mutex_);
  if (!geodesics_) geodesics_ = std::make_unique<Geodesics>(Geodesics{GeodesicSolver(file_.data.mesh), {}});
  auto it = geodesics_->from.find(source);
  if (it == geodesics_->from.end()) it = geodesics_->from.emplace(source, geodesics_->solver.distances_from(source)).first;
  return it->second;
}

dynamics::Rotation Body::rotation() const {
  return dynamics::Rotation::from_period(file_.parameters.period_s, file_.parameters.spin_axis);
}

std::shared_ptr<const raycast::Scene> Body::scene() const {
  std::call_once(scene_once_, [&] {
    if (!scene_) scene_ = std::make_shared<const raycast::Scene>(file_.data.mesh);
  });
  return scene_;
}

const dynamics::CachedField* Body::cached_field() const {
  std::call_once(cached_once_, [&] {
    if (use_cached_ && file_.has_cached_field && !cached_) {
      cached_ = std::make_unique<const dynamics::CachedField>(load_cached_field(path_, *exact_, file_.data.mesh));
    }
  });
  return cached_.get();
}

const dynamics::GravityField& Body::field() const {
  const dynamics::CachedField* cached = cached_field();
  return cached ? static_cast<const dynamics::GravityField&>(*cached) : static_cast<const dynamics::GravityField&>(*exact_);
}

std::shared_ptr<const dynamics::HopSimulator> Body::simulator(const dynamics::HopOptions& options) const {
  // The simulator references the body's field; holding the body beside it keeps that alive.
  struct Held {
    std::shared_ptr<const Body> body;
    dynamics::HopSimulator simulator;
  };
  auto held = std::make_shared<const Held>(Held{shared_from_this(), dynamics::HopSimulator(scene(), field(), rotation(), options)});
  return {held, &held->simulator};
}

}  // namespace hopnav::surface_features
