#pragma once
// Private: what hopnav checks in a shape file before a library reads it. assimp and PCL are kept
// for valid files (they read them well); these checks make sure they only ever see files whose
// structure matches what they declare, so that a cut download or a hostile header is refused
// with a one-line error before a library can abort on it. They are not complete parsers of
// every detail: the reader still runs isolated (isolated.hpp) as the net under them.
#include <string>
#include <string_view>

namespace hopnav::mesh::detail {

/// Extensions (lower case, no dot) hopnav hands to assimp, the formats it fuzzes: obj, ply, stl,
/// off, gltf, glb. assimp reads some forty more; hopnav refuses them (docs/robustness.md).
bool is_assimp_format(const std::string& ext);

/// "obj, ply, stl, off, gltf, glb" for messages.
const char* assimp_format_list();

/// Checks a shape file of an assimp format (is_assimp_format(ext)) before assimp reads it:
/// PLY body against its header (ply_format.hpp), STL size or ASCII structure, OFF counts and
/// indices, OBJ keywords and indices, glTF container, JSON, buffer/view/accessor bounds, node
/// graph and side files. Also bounds the memory the import would take by the input memory limit.
/// `path` is the file (for glTF side files); `bytes` its content. Throws InputError naming it.
/// Returns false for a valid file assimp 5.2 is known to misread: a binary PLY whose first body
/// byte is 0x0a or 0x0d (assimp skips it as a line end and reads every value shifted — or aborts;
/// its issue #5341). Such files go to PCL's PLY reader instead.
[[nodiscard]] bool check_before_assimp(const std::string& ext, std::string_view bytes, const std::string& path);

}  // namespace hopnav::mesh::detail
