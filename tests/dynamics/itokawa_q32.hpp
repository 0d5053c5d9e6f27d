#pragma once
// The q32 Itokawa at 1900 kg/m³ and 12.1324 h, its exact and cached fields, shared by every test
// that needs them. The cached field's build (about 40 s) is the slow part, so it is made once for
// the whole suite: CTest's fixture dynamics_q32_field builds it and writes it to
// $HOPNAV_TEST_Q32_FIELD, and every other test process loads it from there (tests/dynamics/
// CMakeLists.txt), so that each test runs on its own. Without the variable, each process builds it.
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "hopnav/core/file_io.hpp"
#include "hopnav/core/hdf5_file.hpp"
#include "hopnav/dynamics/cached_field.hpp"
#include "hopnav/dynamics/polyhedral_gravity.hpp"
#include "hopnav/dynamics/rotation.hpp"
#include "hopnav/mesh/load.hpp"
#include "test_support.hpp"

namespace hopnav::test {

struct ItokawaQ32 {
  mesh::TriMesh body;
  std::unique_ptr<dynamics::PolyhedralGravity> exact;
  std::unique_ptr<dynamics::CachedField> cached;
  dynamics::Rotation spin = dynamics::Rotation::from_period(12.1324 * 3600.0);
};

/// Null when the shape data are absent.
inline const ItokawaQ32* itokawa_q32() {
  static const std::unique_ptr<ItokawaQ32> instance = []() -> std::unique_ptr<ItokawaQ32> {
    const auto path = shapes_dir() / "itokawa_gaskell_q32_12288f.obj";
    if (!std::filesystem::exists(path)) return nullptr;
    auto s = std::make_unique<ItokawaQ32>();
    s->body = mesh::load_mesh(path).mesh;
    s->exact = std::make_unique<dynamics::PolyhedralGravity>(s->body, 1900.0);
    // The fixture test (HOPNAV_TEST_Q32_WRITE set) builds and writes the file; every other test
    // process with the variable set must find it, never build or write one of its own.
    const char* shared = std::getenv("HOPNAV_TEST_Q32_FIELD");
    const bool writer = std::getenv("HOPNAV_TEST_Q32_WRITE") != nullptr;
    if (shared && *shared && !writer) {
      if (!std::filesystem::exists(shared)) throw std::runtime_error(std::string(shared) + ": the q32 fixture file is missing (run the fixture test dynamics_q32_field)");
      const core::H5File f(shared, core::H5File::Mode::read);
      s->cached = std::make_unique<dynamics::CachedField>(dynamics::CachedField::load(f, *s->exact, "/field"));
      return s;
    }
    dynamics::CachedFieldOptions options;  // defaults, with the tables extended to the escape radius as for sampling
    options.outer_radius_m = -1.0;
    s->cached = std::make_unique<dynamics::CachedField>(*s->exact, options);
    if (shared && *shared) {  // the writer
      core::AtomicFile out(shared);
      {
        core::H5File f(out.temp_path(), core::H5File::Mode::create);
        s->cached->save(f, "/field");
      }
      out.commit();
    }
    const dynamics::CachedFieldStats& st = s->cached->stats();
    std::printf("[q32 Itokawa cached field: %lld nodes, %lld Hermite cells, %lld fitted cells (%lld splits), %lld hanging nodes, "
                "%.1f MB; kernel %s]\n",
                static_cast<long long>(st.nodes), static_cast<long long>(st.hermite_cells), static_cast<long long>(st.fitted_cells),
                static_cast<long long>(st.split_fits), static_cast<long long>(st.hanging_nodes), static_cast<double>(st.bytes) / 1e6,
                dynamics::PolyhedralGravity::kernel_name());
    return s;
  }();
  return instance.get();
}

#define HOPNAV_ITOKAWA_OR_SKIP(var)                                                             \
  const ::hopnav::test::ItokawaQ32* var = ::hopnav::test::itokawa_q32();                        \
  if (!var) GTEST_SKIP() << "shape data not found: itokawa_gaskell_q32_12288f.obj (set HOPNAV_SHAPES_DIR)";

}  // namespace hopnav::test
