#pragma once
// Private: running a third-party reader where its failure cannot take hopnav down with it.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "hopnav/mesh/tri_mesh.hpp"

namespace hopnav::mesh::detail {

/// Runs `work` in a child process and returns the bytes it returned.
///
/// Why a process: Debian's assimp is built with assertions that abort (ai_assert), and assimp and
/// PCL can crash, loop or allocate without bound on malformed files in ways that no check made
/// beforehand rules out completely (glTF alone is a JSON schema, base64 and side files). hopnav
/// checks what it can before calling them (format_checks.hpp); this is the net under those
/// checks: whatever happens in the child becomes an InputError naming `file`, never a dead
/// hopnav.
///
/// In the child, address space is capped at what it has plus input_memory_limit() (not under
/// AddressSanitizer, which reserves terabytes of shadow), an InputError thrown by `work` becomes
/// the same InputError here, std::bad_alloc a memory-limit error, and stderr is captured: the
/// last line it printed (assimp's assertion text, say) is quoted in the error. The child is
/// killed after reader_timeout_s(file_bytes). `reader` names the library part in messages
/// ("assimp's PLY importer").
///
/// HOPNAV_READER_ISOLATION=0 runs `work` in this process instead, for debugging and for fuzzing
/// the libraries themselves.
std::string run_isolated(const std::string& file, std::uint64_t file_bytes, const std::string& reader,
                         const std::function<std::string()>& work);

/// A mesh, notes and a flag as bytes (for the trip from the child), and back. The round trip is
/// exact (doubles are copied bit for bit).
std::string pack_mesh(const TriMesh& mesh, const std::vector<std::string>& notes, bool flag);
TriMesh unpack_mesh(std::string_view bytes, std::vector<std::string>& notes, bool& flag);

}  // namespace hopnav::mesh::detail
