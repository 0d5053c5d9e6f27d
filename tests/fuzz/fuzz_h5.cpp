// libFuzzer target: hopnav's readers of one kind of HDF5 file (HOPNAV_FUZZ_KIND: body, samples or
// policy) on structure-aware mutations of a valid template (h5_mutator.hpp), followed by what the
// commands do next with what they read — for a body file, the exact gravity model, the cached
// field and gravity queries through its octree; for a sample file, the checks `hopnav train`
// makes. Templates: $HOPNAV_FUZZ_TEMPLATES/<kind>.h5 (scripts/fuzz.sh writes them with hopnav).
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "h5_mutator.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/rl/hop_dataset.hpp"
#include "hopnav/rl/policy_file.hpp"
#include "hopnav/surface_features/body_file.hpp"

namespace {

hopnav::fuzz::H5Template& the_template() {
  static hopnav::fuzz::H5Template t;
  return t;
}

void read_body(const std::filesystem::path& path) {
  using namespace hopnav;
  const surface_features::BodyFile b = surface_features::load_body_file(path);
  const auto& p = b.parameters;
  const dynamics::PolyhedralGravity exact(b.gravity_mesh(), p.density_kg_m3, p.G);
  if (!b.has_cached_field) return;
  const dynamics::CachedField field = surface_features::load_cached_field(path, exact, b.data.mesh);
  // Queries on a lattice over twice the body's box: every part of the octree a hop could visit.
  const mesh::Box3 box = mesh::bounding_box(b.data.mesh.vertices);
  const Eigen::Vector3d centre = 0.5 * (box.min + box.max), half = box.extent();
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < 6; ++k) {
        const Eigen::Vector3d x = centre + Eigen::Vector3d((i - 2.5) / 2.5 * half(0), (j - 2.5) / 2.5 * half(1), (k - 2.5) / 2.5 * half(2));
        double u = 0.0;
        Eigen::Vector3d g;
        field.potential_acceleration(x, u, g);
      }
    }
  }
}

void read_samples(const std::filesystem::path& path) {
  using namespace hopnav;
  const rl::SampleFileInfo info = rl::read_sample_info(path);
  const rl::HopSamples samples = rl::read_samples(path);
  rl::validate_samples(samples, info.grid, path.string());
}

void read_policy(const std::filesystem::path& path) { (void)hopnav::rl::load_policy_file(path); }

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  hopnav::fuzz::set_limits();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const char* dir = std::getenv("HOPNAV_FUZZ_TEMPLATES");
  const std::filesystem::path file = std::filesystem::path(dir ? dir : "templates") / (std::string(HOPNAV_FUZZ_KIND) + ".h5");
  if (!hopnav::fuzz::load_template(file, the_template())) {
    std::fprintf(stderr, "fuzz_h5: cannot read the template %s (set HOPNAV_FUZZ_TEMPLATES; scripts/fuzz.sh writes them)\n", file.c_str());
    std::exit(2);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path path = hopnav::fuzz::scratch(std::string(HOPNAV_FUZZ_KIND) + ".h5");
  hopnav::fuzz::mutate(the_template(), path, data, size);
  const std::string kind = HOPNAV_FUZZ_KIND;
  hopnav::fuzz::expect_clean(path.string(), [&] {
    if (kind == "body") read_body(path);
    else if (kind == "samples") read_samples(path);
    else read_policy(path);
  });
  return 0;
}
