// Loading shape models as every command does (load_mesh): what the format checks and the
// isolated reader (docs/robustness.md) cost on valid files. Each shared shape is loaded with the
// reader in a child process (the default) and in-process (HOPNAV_READER_ISOLATION=0); the PLY
// also through the check alone.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "hopnav/core/file_io.hpp"
#include "hopnav/mesh/load.hpp"

namespace {

const char* const kShapes[] = {"itokawa_gaskell64q_49152f.ply", "itokawa_gaskell_q32_12288f.obj", "itokawa_gaskell_q16_3072f.obj"};

void BM_LoadMesh(benchmark::State& state) {
  const std::filesystem::path path = std::filesystem::path(HOPNAV_SHAPES_DIR) / kShapes[state.range(0)];
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("shape data not found: " + path.string()).c_str());
    return;
  }
  if (state.range(1) == 0) ::setenv("HOPNAV_READER_ISOLATION", "0", 1);
  for (auto _ : state) benchmark::DoNotOptimize(hopnav::mesh::load_mesh(path).mesh.num_faces());
  ::unsetenv("HOPNAV_READER_ISOLATION");
  state.SetLabel(std::string(kShapes[state.range(0)]) + (state.range(1) ? ", isolated" : ", in-process"));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(std::filesystem::file_size(path)));
}
BENCHMARK(BM_LoadMesh)->ArgsProduct({{0, 1, 2}, {1, 0}})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
