// Uses the installed hopnav libraries: a generated body, its gravity, a ray and a colour map (through
// the forwarding header hopnav/raycast/colormap.hpp, so that the moved headers keep working).
#include <cstdio>

#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/raycast/colormap.hpp"
#include "hopnav/raycast/scene.hpp"
#include "hopnav/rl/hop_dataset.hpp"

int main() {
  hopnav::mesh::GenerateOptions o;
  o.kind = hopnav::mesh::BodyKind::sphere;
  o.target_faces = 320;
  const hopnav::mesh::TriMesh body = hopnav::mesh::generate_body(o);
  const hopnav::dynamics::PolyhedralGravity gravity(body, 2000.0);
  double potential = 0.0;
  Eigen::Vector3d acceleration;
  gravity.potential_acceleration(Eigen::Vector3d(200.0, 0.0, 0.0), potential, acceleration);
  const double g = acceleration.norm();
  const hopnav::raycast::Scene scene(body);
  const auto hit = scene.first_hit(Eigen::Vector3d(300.0, 0.0, 0.0), Eigen::Vector3d::Zero());
  const hopnav::rl::ActionGrid grid;
  std::printf("g %.6g m/s^2, hit %.3f m, actions %d, viridis(1) red %.2f\n", g, hit ? hit->point.x() : -1.0, grid.size(),
              static_cast<double>(hopnav::raycast::colour_at(hopnav::raycast::Colormap::viridis, 1.0)(0)));
  return hit && g > 0.0 ? 0 : 1;
}
