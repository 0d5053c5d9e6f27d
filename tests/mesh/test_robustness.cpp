// What keeps a hostile or broken input file from crashing, hanging or exhausting hopnav: the
// isolated reader (a child process), the input memory limit, the format allow-list and the checks
// made before assimp; and that valid files load exactly as before (docs/robustness.md).
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstring>
#include <sstream>
#include <cstdlib>
#include <thread>

#include <nlohmann/json.hpp>

#include "../../mesh/src/assimp_io.hpp"
#include "../../mesh/src/isolated.hpp"
#include "hopnav/core/file_io.hpp"
#include "hopnav/core/error.hpp"
#include "hopnav/mesh/generate.hpp"
#include "hopnav/core/limits.hpp"
#include "hopnav/mesh/load.hpp"
#include "hopnav/mesh/mass_properties.hpp"
#include "mesh_builders.hpp"
#include "test_support.hpp"

using namespace hopnav;
using namespace hopnav::mesh;
using namespace hopnav::core;
using hopnav::test::TempDir;

namespace {

/// The InputError `f` throws; fails the test when it throws none.
template <class F>
InputError error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("", "");
}

/// Sets an environment variable for the scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_.empty()) ::unsetenv(name_);
    else ::setenv(name_, old_.c_str(), 1);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::string old_;
};

/// `mesh` written by one of assimp's exporters (the formats hopnav reads, written by another
/// program than hopnav's own parsers read). "gltf2" is the .glb with its BIN chunk moved into a
/// base64 data URI (assimp's own .gltf export names a side file only its blob interface knows).
void export_with_assimp(const TriMesh& mesh, const std::string& format, const std::filesystem::path& path) {
  if (format != "gltf2") {
    write_file_atomically(path, detail::encode_with_assimp(mesh, format, path.string()));
    return;
  }
  const std::string glb = detail::encode_with_assimp(mesh, "glb2", path.string());
  std::uint32_t json_length = 0, bin_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  std::memcpy(&bin_length, glb.data() + 20 + json_length, 4);
  nlohmann::json doc = nlohmann::json::parse(glb.substr(20, json_length));
  const std::string bin = glb.substr(28 + json_length, bin_length);
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  auto byte = [&](std::size_t i) { return static_cast<std::uint32_t>(static_cast<unsigned char>(bin[i])); };
  for (std::size_t i = 0; i < bin.size(); i += 3) {
    const std::size_t left = bin.size() - i;
    const std::uint32_t n = byte(i) << 16 | (left > 1 ? byte(i + 1) << 8 : 0) | (left > 2 ? byte(i + 2) : 0);
    b64 += digits[(n >> 18) & 63];
    b64 += digits[(n >> 12) & 63];
    b64 += left > 1 ? digits[(n >> 6) & 63] : '=';
    b64 += left > 2 ? digits[n & 63] : '=';
  }
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + b64;
  write_file_atomically(path, doc.dump());
}

}  // namespace

TEST(Limits, ByteSizes) {
  EXPECT_EQ(parse_byte_size("1073741824", "s"), std::uint64_t{1} << 30);
  EXPECT_EQ(parse_byte_size("512M", "s"), std::uint64_t{512} << 20);
  EXPECT_EQ(parse_byte_size("8g", "s"), std::uint64_t{8} << 30);
  EXPECT_EQ(parse_byte_size("2GiB", "s"), std::uint64_t{2} << 30);
  EXPECT_EQ(parse_byte_size("3KB", "s"), 3072u);
  for (const char* bad : {"", "G", "0", "-5M", "1.5G", "12Q", "99999999999T"}) {
    EXPECT_EQ(error_of([&] { parse_byte_size(bad, "--max-input-memory"); }).source(), "--max-input-memory") << bad;
  }
  EXPECT_EQ(format_bytes(37), "37 bytes");
  EXPECT_EQ(format_bytes(std::uint64_t{3} << 29), "1.5 GiB");
}

TEST(Limits, InputMemoryLimitFromTheEnvironmentAndTheOption) {
  ScopedEnv env("HOPNAV_MAX_INPUT_MEMORY", "64M");
  set_input_memory_limit(0);
  EXPECT_EQ(input_memory_limit(), std::uint64_t{64} << 20);
  set_input_memory_limit(std::uint64_t{1} << 20);  // the option wins
  EXPECT_EQ(input_memory_limit(), std::uint64_t{1} << 20);
  const InputError e = error_of([] { check_input_allocation("big.ply", std::uint64_t{3} << 20, "importing it"); });
  EXPECT_EQ(e.source(), "big.ply");
  EXPECT_NE(std::string(e.what()).find("would need 3.0 MiB, above the input memory limit of 1.0 MiB"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("--max-input-memory"), std::string::npos);
  check_input_allocation("big.ply", std::uint64_t{1} << 20, "importing it");  // at the limit: fine
  set_input_memory_limit(0);
  {
    ScopedEnv bad("HOPNAV_MAX_INPUT_MEMORY", "lots");
    EXPECT_EQ(error_of([] { (void)input_memory_limit(); }).source(), "HOPNAV_MAX_INPUT_MEMORY");
  }
}

TEST(Limits, AFileBeyondTheLimitIsRefusedBeforeItIsRead) {
  TempDir d;
  const auto path = d.write("shape.obj", hopnav::test::to_pds_tab(hopnav::test::box_mesh()));
  set_input_memory_limit(64);
  const InputError e = error_of([&] { load_mesh(path); });
  set_input_memory_limit(0);
  EXPECT_EQ(e.source(), path.string());
  EXPECT_NE(std::string(e.what()).find("above the input memory limit of 64 bytes"), std::string::npos) << e.what();
}

TEST(Isolated, ReturnsWhatTheChildReturnedBitForBit) {
  std::string big(3 << 20, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>((i * 2654435761u) >> 13);
  EXPECT_EQ(detail::run_isolated("f", 10, "a reader", [&] { return big; }), big);
  const TriMesh box = hopnav::test::box_mesh(1.0 / 3.0, 2.0, 1e-300);
  std::vector<std::string> notes;
  bool flag = false;
  const TriMesh back = detail::unpack_mesh(detail::run_isolated("f", 10, "a reader", [&] { return detail::pack_mesh(box, {"a", "bc"}, true); }),
                                           notes, flag);
  EXPECT_EQ(mesh_digest(back), mesh_digest(box));
  EXPECT_EQ(notes, (std::vector<std::string>{"a", "bc"}));
  EXPECT_TRUE(flag);
}

TEST(Isolated, AnInputErrorInTheChildIsTheSameErrorHere) {
  const InputError e = error_of([] { detail::run_isolated("shape.glb", 10, "a reader", []() -> std::string { throw InputError("other", "bad accessor"); }); });
  EXPECT_EQ(e.source(), "shape.glb");
  EXPECT_EQ(e.problem(), "bad accessor");
}

TEST(Isolated, AnAbortBecomesAOneLineErrorQuotingWhatTheLibraryPrinted) {
  const InputError e = error_of([] {
    detail::run_isolated("cut.ply", 10, "assimp's PLY importer", []() -> std::string {
      std::fputs("ai_assert failure in TriangulateProcess.cpp(238): numOut != pMesh->mNumFaces\n", stderr);
      std::abort();
    });
  });
  const std::string what = e.what();
  EXPECT_EQ(e.source(), "cut.ply");
  EXPECT_NE(what.find("assimp's PLY importer crashed on this file (SIGABRT)"), std::string::npos) << what;
  EXPECT_NE(what.find("it said: ai_assert failure in TriangulateProcess.cpp(238)"), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos);
}

TEST(Isolated, ACrashBecomesAnError) {
  const InputError e = error_of([] {
    detail::run_isolated("x.stl", 10, "a reader", []() -> std::string {
      ::raise(SIGSEGV);
      return "";
    });
  });
  EXPECT_NE(std::string(e.what()).find("crashed on this file (SIGSEGV)"), std::string::npos) << e.what();
}

TEST(Isolated, AReaderThatNeverFinishesIsStopped) {
  ScopedEnv timeout("HOPNAV_READER_TIMEOUT_S", "0.5");
  const auto start = std::chrono::steady_clock::now();
  const InputError e = error_of([] {
    detail::run_isolated("loop.gltf", 10, "assimp's GLTF importer", []() -> std::string {
      std::this_thread::sleep_for(std::chrono::seconds(30));
      return "";
    });
  });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
  EXPECT_NE(std::string(e.what()).find("did not finish within 1 s"), std::string::npos) << e.what();
}

TEST(Isolated, AReaderThatAllocatesWithoutBoundMeetsTheMemoryLimit) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the address-space cap is not used under AddressSanitizer";
#endif
  set_input_memory_limit(std::uint64_t{256} << 20);
  const InputError e = error_of([] {
    detail::run_isolated("huge.obj", 10, "a reader", []() -> std::string {
      std::vector<std::vector<char>> hog;
      for (int i = 0; i < 64; ++i) hog.emplace_back(std::size_t{64} << 20, 'x');  // 4 GiB
      return "";
    });
  });
  set_input_memory_limit(0);
  EXPECT_NE(std::string(e.what()).find("ran out of memory within the input memory limit of 256 MiB"), std::string::npos) << e.what();
}

TEST(Formats, OnlyTheFuzzedAssimpFormatsAreRead) {
  TempDir d;
  for (const char* name : {"model.fbx", "model.dae", "model.3ds", "model.x", "model.blend"}) {
    const InputError e = error_of([&] { load_mesh(d.write(name, "solid nothing\n")); });
    EXPECT_NE(std::string(e.what()).find("unrecognized shape format for extension"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("obj, ply, stl, off, gltf, glb"), std::string::npos) << e.what();
  }
}

TEST(Formats, EveryAcceptedFormatReadsTheSameShape) {
  TempDir d;
  GenerateOptions options;
  options.kind = BodyKind::ellipsoid;
  options.target_faces = 320;
  options.semi_axes_m = Eigen::Vector3d(30.0, 20.0, 15.0);
  const TriMesh body = generate_body(options);
  const MassProperties reference = mass_properties(body, 1.0);
  // assimp has no OFF exporter: written here.
  std::ostringstream off;
  off.precision(9);
  off << "OFF\n" << body.num_vertices() << " " << body.num_faces() << " 0\n";
  for (Eigen::Index i = 0; i < body.num_vertices(); ++i) off << body.vertices(i, 0) << " " << body.vertices(i, 1) << " " << body.vertices(i, 2) << "\n";
  for (Eigen::Index f = 0; f < body.num_faces(); ++f) off << "3 " << body.faces(f, 0) << " " << body.faces(f, 1) << " " << body.faces(f, 2) << "\n";
  d.write("a.off", off.str());
  for (const auto& [format, file] : {std::pair{"objnomtl", "a.obj"}, {"ply", "a.ply"}, {"plyb", "b.ply"}, {"stl", "a.stl"}, {"stlb", "b.stl"},
                                     {"", "a.off"}, {"gltf2", "a.gltf"}, {"glb2", "a.glb"}}) {
    if (*format) export_with_assimp(body, format, d / file);
    const LoadedMesh m = load_mesh(d / file, {Units::m});
    // The same solid: counts after welding, and volume, area and box to float precision.
    EXPECT_EQ(m.mesh.num_faces(), body.num_faces()) << file;
    EXPECT_EQ(m.mesh.num_vertices(), body.num_vertices()) << file;
    const MassProperties p = mass_properties(m.mesh, 1.0);
    EXPECT_NEAR(p.volume_m3, reference.volume_m3, 1e-5 * reference.volume_m3) << file << " (" << m.format << ")";
    EXPECT_NEAR(p.area_m2, reference.area_m2, 1e-5 * reference.area_m2) << file;
    EXPECT_LT((bounding_box(m.mesh.vertices).extent() - bounding_box(body.vertices).extent()).cwiseAbs().maxCoeff(), 1e-4) << file;
  }
}

TEST(Formats, SharedShapesLoadExactlyAsBefore) {
  // Digests of every shared shape as loaded before the format checks and the isolated reader
  // existed (same vertices, faces and order, bit for bit).
  const std::pair<const char*, const char*> shapes[] = {
      {"castalia_hudson_4092f.obj", "6688d3e5ebd5d99417590686ea51601d"},
      {"itokawa_gaskell64q_49152f_raw25350v.obj", "8e3270aec2b3b7b19b8ea47a273afd1b"},
      {"itokawa_gaskell_q16_3072f.obj", "92d6626a676f7acf996e177e92d5f9cc"},
      {"itokawa_gaskell_q32_12288f.obj", "21e5f21bea2908cc90b35dc1c1df25ad"},
      {"itokawa_gaskell_q8_768f.obj", "8ae6c142e53afc3a08fd4808f59f0d3e"},
      {"kleopatra_ostro_radar_4092f.obj", "8df9fd472443936b6c0a3edcc1609061"},
      {"itokawa_gaskell64q_49152f.ply", "450ec13793a227ec19252e932162351f"},
      {"eros_thomas_7790f.tab", "1e893c8388f8fabff6238b67df1a9716"},
      {"itokawa_ostro_radar_12192f.tab", "08d9d14b7abf7295af623f219ea48eba"},
      {"eros_thomas_1708f.txt", "67ab6b74be0054e5cc64fbfc7422f6be"},
  };
  int found = 0;
  for (const auto& [name, digest] : shapes) {
    const auto path = hopnav::test::shapes_dir() / name;
    if (!std::filesystem::exists(path)) continue;
    ++found;
    EXPECT_EQ(mesh_digest(load_mesh(path).mesh), digest) << name;
  }
  if (found == 0) GTEST_SKIP() << "shape data not found in " << hopnav::test::shapes_dir() << " (set HOPNAV_SHAPES_DIR)";
}

TEST(Formats, PlyChecksMatchTheBodyToTheHeader) {
  TempDir d;
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(load_mesh(d.write("ok.ply", head + body)).mesh.num_faces(), 1);
  const std::pair<std::string, std::string> bad[] = {
      {head + "0 0 0\n1 0 0\n", "truncated: the header declares 3 vertex rows, the file ends in row 2"},
      {head + "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "too few values"},
      {head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n", "more values than the header declares"},
      {head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "vertex index 3 out of range (3 vertices)"},
      {head + "0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n", "not a number: 'x'"},
      {head + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", "not an integer: '1.5'"},
      {head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\f\n", "control character"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty \vfloat x\n", "control character"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "without end_header"},
      {"ply\nformat ascii 2.0\nend_header\n", "unsupported version"},
      {"ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "bad count"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty half x\nend_header\n", "unknown type 'half'"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
       "end_header\n0 0 0\n300 0 0 0\n", "out of its type's range"},
  };
  for (const auto& [text, expected] : bad) {
    const InputError e = error_of([&] { load_mesh(d.write("bad.ply", text)); });
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what() << "\nexpected: " << expected;
  }
}
