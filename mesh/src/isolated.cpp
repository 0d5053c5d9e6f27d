#include "isolated.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>

#include "hopnav/core/error.hpp"
#include "hopnav/core/limits.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define HOPNAV_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HOPNAV_ASAN 1
#endif
#endif
#if defined(HOPNAV_ASAN)
#include <sanitizer/common_interface_defs.h>
#endif

namespace hopnav::mesh::detail {

namespace {

bool isolation_enabled() {
  const char* env = std::getenv("HOPNAV_READER_ISOLATION");
  if (env == nullptr) return true;
  const std::string v = env;
  return !(v == "0" || v == "off" || v == "no" || v == "false");
}

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

#if !defined(HOPNAV_ASAN)
/// Current address-space size of this process [bytes], from /proc/self/statm.
std::uint64_t address_space_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}
#endif

constexpr int kChildSanitizerExit = 86;

[[noreturn]] void child(int out, int err, const std::function<std::string()>& work) {
  ::dup2(err, STDERR_FILENO);
  ::dup2(err, STDOUT_FILENO);
  // Default actions, so that a crash ends this process and nothing inherited (a fuzzer's crash
  // handler, say) writes files on its behalf; a sanitizer report ends it the same way.
  for (const int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL, SIGTRAP, SIGPIPE}) ::signal(sig, SIG_DFL);
#if defined(HOPNAV_ASAN)
  __sanitizer_set_death_callback([] { ::_exit(kChildSanitizerExit); });
#else
  const std::uint64_t cap = address_space_bytes() + core::input_memory_limit();
  const rlimit limit{static_cast<rlim_t>(cap), static_cast<rlim_t>(cap)};
  ::setrlimit(RLIMIT_AS, &limit);
#endif
  // A tag byte, then the result or the message (appended: GCC 12 warns falsely on "R" + s).
  std::string reply(1, 'R');
  try {
    reply += work();
  } catch (const InputError& e) {
    reply.assign(1, 'E');
    reply += e.problem();
  } catch (const std::bad_alloc&) {
    reply.assign(1, 'M');
  } catch (const std::exception& e) {
    reply.assign(1, 'X');
    reply += e.what();
  }
  const bool ok = write_all(out, reply.data(), reply.size());
  // _exit: no atexit handlers or destructors of the parent's state (HDF5, TBB) run twice.
  ::_exit(ok ? 0 : 1);
}

std::string last_line(const std::string& text) {
  std::size_t end = text.find_last_not_of(" \r\n\t");
  if (end == std::string::npos) return "";
  const std::size_t start = text.find_last_of('\n', end);
  std::string line = text.substr(start == std::string::npos ? 0 : start + 1, end + 1 - (start == std::string::npos ? 0 : start + 1));
  for (char& c : line) {
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = ' ';
  }
  if (line.size() > 200) line = line.substr(0, 200) + "...";
  return line;
}

}  // namespace

std::string run_isolated(const std::string& file, std::uint64_t file_bytes, const std::string& reader,
                         const std::function<std::string()>& work) {
  if (!isolation_enabled()) return work();
  const double timeout_s = core::reader_timeout_s(file_bytes);
  const std::uint64_t limit = core::input_memory_limit();
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw InternalError(file + ": cannot start the reader process (pipe: " + std::strerror(errno) + ")");
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]);
    ::close(out[1]);
    throw InternalError(file + ": cannot start the reader process (pipe: " + std::strerror(errno) + ")");
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    for (const int fd : {out[0], out[1], err[0], err[1]}) ::close(fd);
    throw InternalError(file + ": cannot start the reader process (fork: " + std::strerror(errno) + ")");
  }
  if (pid == 0) {
    ::close(out[0]);
    ::close(err[0]);
    child(out[1], err[1], work);
  }
  ::close(out[1]);
  ::close(err[1]);
  std::string reply, messages;
  bool timed_out = false, too_big = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open = 2;
  char buffer[1 << 16];
  while (open > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    const int ready = ::poll(fds, 2, static_cast<int>(std::min<long long>(left, 1 << 30)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) break;
    for (pollfd& p : fds) {
      if (p.fd < 0 || (p.revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      const ssize_t n = ::read(p.fd, buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ::close(p.fd);
        p.fd = -1;
        --open;
        continue;
      }
      if (p.fd == out[0]) {
        reply.append(buffer, static_cast<std::size_t>(n));
        if (reply.size() > limit + 4096) too_big = true;
      } else {
        messages.append(buffer, static_cast<std::size_t>(n));
        if (messages.size() > 8192) messages.erase(0, messages.size() - 4096);
      }
    }
    if (too_big) break;
  }
  for (const pollfd& p : fds) {
    if (p.fd >= 0) ::close(p.fd);
  }
  if (timed_out || too_big) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::string said = last_line(messages);
  const std::string quoted = said.empty() ? "" : " (it said: " + said + ")";
  if (timed_out) {
    throw InputError(file, reader + " did not finish within " + std::to_string(static_cast<long long>(std::ceil(timeout_s))) +
                               " s, so the file was refused (a malformed file can make it loop; for a genuine large file raise "
                               "HOPNAV_READER_TIMEOUT_S)");
  }
  if (too_big) core::check_input_allocation(file, reply.size(), reader + "'s result");
  if (WIFSIGNALED(status)) {
    const char* name = ::sigabbrev_np(WTERMSIG(status));
    throw InputError(file, reader + " crashed on this file (SIG" + std::string(name ? name : "?") + ")" + quoted +
                               ": the file is malformed, cut short or uses something hopnav does not support");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || reply.empty()) {
    throw InputError(file, reader + " failed on this file" + quoted + ": the file is malformed, cut short or uses something hopnav "
                                     "does not support");
  }
  switch (reply[0]) {
    case 'R': return reply.substr(1);
    case 'E': throw InputError(file, reply.substr(1));
    case 'M':
      throw InputError(file, reader + " ran out of memory within the input memory limit of " + core::format_bytes(limit) +
                                 " (a malformed file can claim any size; for a genuine large file raise --max-input-memory or "
                                 "HOPNAV_MAX_INPUT_MEMORY)");
    default: break;
  }
  throw InternalError(file + ": " + reader + ": " + reply.substr(1));
}

namespace {

template <typename T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

class Cursor {
 public:
  explicit Cursor(std::string_view b) : b_(b) {}
  template <typename T>
  T get() {
    T v;
    take(&v, sizeof v);
    return v;
  }
  void take(void* dst, std::size_t n) {
    if (n == 0) return;  // an empty matrix has no storage to copy to
    if (n > b_.size() - pos_) throw InternalError("isolated reader: short reply");
    std::memcpy(dst, b_.data() + pos_, n);
    pos_ += n;
  }

 private:
  std::string_view b_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string pack_mesh(const TriMesh& mesh, const std::vector<std::string>& notes, bool flag) {
  std::string out;
  out.reserve(static_cast<std::size_t>(mesh.vertices.size()) * 8 + static_cast<std::size_t>(mesh.faces.size()) * 4 + 64);
  put(out, static_cast<std::uint64_t>(mesh.num_vertices()));
  put(out, static_cast<std::uint64_t>(mesh.num_faces()));
  put(out, static_cast<std::uint8_t>(flag));
  put(out, static_cast<std::uint32_t>(notes.size()));
  for (const std::string& n : notes) {
    put(out, static_cast<std::uint32_t>(n.size()));
    out += n;
  }
  out.append(reinterpret_cast<const char*>(mesh.vertices.data()), static_cast<std::size_t>(mesh.vertices.size()) * sizeof(double));
  out.append(reinterpret_cast<const char*>(mesh.faces.data()), static_cast<std::size_t>(mesh.faces.size()) * sizeof(std::int32_t));
  return out;
}

TriMesh unpack_mesh(std::string_view bytes, std::vector<std::string>& notes, bool& flag) {
  Cursor in(bytes);
  const auto nv = in.get<std::uint64_t>();
  const auto nf = in.get<std::uint64_t>();
  flag = in.get<std::uint8_t>() != 0;
  const auto count = in.get<std::uint32_t>();
  for (std::uint32_t i = 0; i < count; ++i) {
    std::string n(in.get<std::uint32_t>(), '\0');
    in.take(n.data(), n.size());
    notes.push_back(std::move(n));
  }
  if (nv > bytes.size() / 24 || nf > bytes.size() / 12) throw InternalError("isolated reader: inconsistent reply");
  TriMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(nv), 3);
  mesh.faces.resize(static_cast<Eigen::Index>(nf), 3);
  in.take(mesh.vertices.data(), static_cast<std::size_t>(nv) * 3 * sizeof(double));
  in.take(mesh.faces.data(), static_cast<std::size_t>(nf) * 3 * sizeof(std::int32_t));
  return mesh;
}

}  // namespace hopnav::mesh::detail
