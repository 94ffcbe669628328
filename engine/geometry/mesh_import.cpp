#include "engine/geometry/mesh_import.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <vector>

extern char** environ;

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kImporterName = "graspd-mesh-import";

/// A pipe whose ends close with it (both close-on-exec: no other child inherits them).
struct Pipe {
  int read_fd = -1, write_fd = -1;
  Pipe() {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("cannot create a pipe: ") + std::strerror(errno));
    read_fd = fds[0];
    write_fd = fds[1];
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  ~Pipe() {
    close_write();
    if (read_fd >= 0) ::close(read_fd);
  }
  void close_write() {
    if (write_fd >= 0) ::close(write_fd);
    write_fd = -1;
  }
};

/// Starts the importer on `path`, its standard output into `stdout_fd`, standard input from
/// /dev/null, its signals at their defaults and none blocked (whatever this process blocks).
pid_t spawn_importer(const std::string& exe, const std::string& path, const MeshImportLimits& limits, int stdout_fd) {
  std::vector<std::string> args = {exe, "--max-memory-bytes", std::to_string(limits.max_memory_bytes), path};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, stdout_fd, STDOUT_FILENO);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (const int sig : {SIGPIPE, SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGCHLD, SIGUSR1, SIGUSR2, SIGALRM}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start the mesh importer " + exe + ": " + std::strerror(rc));
  return pid;
}

enum class ReadEnd { end_of_file, timeout, too_big, error };

/// Reads `fd` to its end, until `deadline`, at most `max_bytes` (errno of a failed read in `error_number`).
ReadEnd read_reply(int fd, Clock::time_point deadline, std::uint64_t max_bytes, std::string& out, int& error_number) {
  std::array<char, 1 << 16> buffer;
  for (;;) {
    const auto left_ms = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left_ms <= 0) return ReadEnd::timeout;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left_ms, 1000)));
    if (ready < 0 && errno != EINTR) {
      error_number = errno;
      return ReadEnd::error;
    }
    if (ready <= 0) continue;
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n < 0) {
      error_number = errno;
      return ReadEnd::error;
    }
    if (n == 0) return ReadEnd::end_of_file;
    if (out.size() + static_cast<std::size_t>(n) > max_bytes) return ReadEnd::too_big;
    out.append(buffer.data(), static_cast<std::size_t>(n));
  }
}

/// Waits for the importer until `deadline`, then kills it. The wait status, or -1 when the
/// child was reaped elsewhere (SIGCHLD ignored) and its status is unknown.
int wait_importer(pid_t pid, Clock::time_point deadline, bool& killed) {
  killed = false;
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -1;
    if (Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  killed = true;
  ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return status;
}

std::string seconds_text(double seconds) {
  return std::to_string(static_cast<long long>(std::ceil(seconds))) + " s";
}

/// Why an importer that ended with `status` and sent `reply` gave no mesh ("" when it did).
std::string failure_of(int status, const std::string& reply) {
  if (status != -1 && WIFSIGNALED(status))
    return std::string("the mesh importer crashed on the file (signal ") + std::to_string(WTERMSIG(status)) + ", " +
           strsignal(WTERMSIG(status)) + ")";
  if (status != -1 && WIFEXITED(status) && WEXITSTATUS(status) != 0 && reply.empty())
    return "the mesh importer failed (exit status " + std::to_string(WEXITSTATUS(status)) + ")";
  return "";
}

}  // namespace

std::string mesh_importer_path() {
  if (const char* named = std::getenv("GRASPD_MESH_IMPORTER"); named != nullptr && *named != '\0') {
    if (::access(named, X_OK) != 0) throw std::runtime_error(std::string("GRASPD_MESH_IMPORTER=") + named + " is not an executable file");
    return named;
  }
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(self.parent_path() / kImporterName);
  candidates.emplace_back(GRASPD_BUILD_MESH_IMPORTER);
  candidates.emplace_back(GRASPD_INSTALL_MESH_IMPORTER);
  for (const fs::path& c : candidates) {
    if (::access(c.c_str(), X_OK) == 0) return c.string();
  }
  throw std::runtime_error(std::string("the mesh importer ") + kImporterName + " is missing (looked beside this program, in " +
                           GRASPD_BUILD_MESH_IMPORTER + " and " + GRASPD_INSTALL_MESH_IMPORTER +
                           "; GRASPD_MESH_IMPORTER names another)");
}

MeshTriangles import_mesh(const std::string& path, const MeshImportLimits& limits) {
  if (!(limits.max_seconds > 0.0) || !std::isfinite(limits.max_seconds))
    throw std::runtime_error("the mesh import time limit must be a positive number of seconds");
  const std::string exe = mesh_importer_path();
  Pipe pipe;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(limits.max_seconds));
  const pid_t pid = spawn_importer(exe, path, limits, pipe.write_fd);
  pipe.close_write();
  std::string reply;
  int read_errno = 0;
  ReadEnd end = ReadEnd::error;
  try {
    end = read_reply(pipe.read_fd, deadline, limits.max_reply_bytes, reply, read_errno);
  } catch (...) {  // out of memory for the reply: the child is stopped and reaped, not left behind
    bool killed = false;
    wait_importer(pid, Clock::now(), killed);
    throw;
  }
  bool killed = false;
  const int status = wait_importer(pid, end == ReadEnd::end_of_file ? deadline : Clock::now(), killed);
  if (end == ReadEnd::timeout || (killed && end == ReadEnd::end_of_file))
    throw std::runtime_error("assimp did not finish reading the file within " + seconds_text(limits.max_seconds) +
                             " (the importer was stopped; --mesh-import-seconds sets the limit)");
  if (end == ReadEnd::too_big)
    throw std::runtime_error("the mesh has more triangles than the import limit of " +
                             std::to_string(limits.max_reply_bytes >> 20) + " MiB allows");
  if (end == ReadEnd::error) throw std::runtime_error(std::string("cannot read the mesh importer's reply: ") + std::strerror(read_errno));
  if (const std::string failure = failure_of(status, reply); !failure.empty()) throw std::runtime_error(failure);
  return decode_mesh_reply(reply);
}

}  // namespace graspd::engine
