// The TetGen worker process: the PLC written to a private temporary directory, the
// worker spawned, waited for (with a timeout, progress and cancellation) and its
// mesh read back.
#include "mesh/worker_process.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "mesh/tetgen_io.h"

extern char** environ;

namespace vitrify {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string s = ss.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

// The exchange files the worker process reads and writes.
constexpr const char* kTempFiles[] = {"/in.plc", "/out.mesh", "/stderr.txt"};
constexpr const char* kTempPrefix = "vitrify-tetgen-";

void remove_temp_dir(const std::string& path) {
  for (const char* f : kTempFiles) std::remove((path + f).c_str());
  rmdir(path.c_str());
}

// A private temporary directory, removed with its files on destruction. While it
// exists its creator holds an advisory lock on it (flock, released by the kernel when
// the process dies, also by SIGKILL), so a later run can tell a folder left by a
// killed run from one in use and remove it: every exit path leaves no folder, the
// killed one's at the next mesh.
class TempDir {
 public:
  TempDir() {
    const char* env = std::getenv("TMPDIR");
    const std::string base = env && *env ? env : "/tmp";
    remove_stale(base);
    std::string tmpl = base + "/" + kTempPrefix + std::to_string(getpid()) + "-XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!mkdtemp(buf.data())) throw MeshingError("cannot create a temporary directory in " + base + ": " + std::strerror(errno));
    path_ = buf.data();
    fd_ = open(path_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd_ < 0 || flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      if (fd_ >= 0) close(fd_);
      rmdir(path_.c_str());
      throw MeshingError("cannot lock the temporary directory " + path_);
    }
  }
  ~TempDir() {
    remove_temp_dir(path_);
    close(fd_);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const char* name) const { return path_ + "/" + name; }

 private:
  // Folders of this user named vitrify-tetgen-PID-*, whose creator PID is gone and
  // whose lock nobody holds (the lock also covers a PID reused, or one of another PID
  // namespace sharing the folder): left by a killed run.
  static void remove_stale(const std::string& base) {
    DIR* d = opendir(base.c_str());
    if (!d) return;
    while (const dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name.rfind(kTempPrefix, 0) != 0) continue;
      char* end = nullptr;
      const long pid = std::strtol(name.c_str() + std::strlen(kTempPrefix), &end, 10);
      if (pid <= 0 || *end != '-' || (kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH)) continue;
      const std::string path = base + "/" + name;
      struct stat st {};
      if (lstat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != geteuid()) continue;
      const int fd = open(path.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
      if (fd < 0) continue;
      if (flock(fd, LOCK_EX | LOCK_NB) == 0) remove_temp_dir(path);
      close(fd);
    }
    closedir(d);
  }

  std::string path_;
  int fd_ = -1;
};

}  // namespace

TetMesh tetrahedralize(const Plc& plc, const MeshOptions& options, const ProgressCallback& progress) {
  if (!(options.max_tet_volume > 0)) throw std::invalid_argument("tetrahedralize: max_tet_volume must be > 0");
  if (!(options.radius_edge >= 1.0)) throw std::invalid_argument("tetrahedralize: radius_edge must be >= 1");
  if (options.worker.empty() || access(options.worker.c_str(), X_OK) != 0)
    throw MeshingError("the TetGen worker '" + options.worker + "' is missing or not executable (rebuild with ./setup)");
  TempDir dir;
  const std::string in = dir.file("in.plc"), out = dir.file("out.mesh"), err = dir.file("stderr.txt");
  if (!(options.max_grain_face_area >= 0)) throw std::invalid_argument("tetrahedralize: max_grain_face_area must be >= 0");
  if (!plc.facet_markers.empty() && plc.facet_markers.size() != plc.facets.size())
    throw std::invalid_argument("tetrahedralize: one marker per facet (or none)");
  tetgen_io::write_plc(in, {plc, options.max_tet_volume, options.radius_edge, options.max_grain_face_area});

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  // The worker dies with this process and has the same time limit as processor time
  // of its own (tools/tetgen_worker.cpp), so that nothing is left running when this
  // process is killed (SIGKILL leaves it no chance to kill the worker).
  std::string parent = std::to_string(getpid()), cpu = std::to_string(std::max(1.0, std::ceil(options.timeout_s)));
  std::vector<char*> argv{const_cast<char*>(options.worker.c_str()), const_cast<char*>(in.c_str()),
                          const_cast<char*>(out.c_str()), parent.data(), cpu.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, options.worker.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw MeshingError("cannot start the TetGen worker: " + std::string(std::strerror(rc)));

  // Wait, with a timeout; the worker is killed if it hangs or the caller cancels.
  // Progress is an estimate: about 3.6 tetrahedra per largest-tet volume of the PLC's
  // bounding box, made at about 50 000 per second (measured on the paper's case).
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const Vec3& p : plc.points) lo = cwise_min(lo, p), hi = cwise_max(hi, p);
  const Vec3 ext = hi - lo;
  const double expected_s = std::max(1.0, 3.6 * ext.x * ext.y * ext.z / options.max_tet_volume / 5e4);
  Progress report(progress, "mesh");
  int status = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + std::chrono::duration<double>(options.timeout_s);
  auto last_poll = start;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0) throw MeshingError("lost the TetGen worker: " + std::string(std::strerror(errno)));
    const auto now = std::chrono::steady_clock::now();
    if (now > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      throw MeshingError("TetGen did not finish within " + std::to_string(options.timeout_s) + " s");
    }
    if (progress && now - last_poll > std::chrono::milliseconds(100)) {
      last_poll = now;
      const double elapsed = std::chrono::duration<double>(now - start).count();
      try {
        report.report(std::min(0.95, elapsed / expected_s), true);
      } catch (...) {  // Cancelled, or an exception from the callback: stop the worker first
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        throw;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  report.report(1.0);
  const std::string message = read_text(err);
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU)
    throw MeshingError("TetGen did not finish within its processor time limit of " + cpu + " s");
  if (WIFSIGNALED(status))
    throw MeshingError("TetGen crashed (signal " + std::to_string(WTERMSIG(status)) + ")" +
                       (message.empty() ? "" : ": " + message));
  const int code = WEXITSTATUS(status);
  if (code == tetgen_io::kExitIntersecting) throw MeshingError("invalid PLC: " + message);
  if (code != tetgen_io::kExitOk) throw MeshingError(message.empty() ? "TetGen worker failed (exit " + std::to_string(code) + ")" : message);

  tetgen_io::MeshFile m = tetgen_io::read_mesh(out);
  TetMesh mesh;
  mesh.points = std::move(m.points);
  mesh.tets = std::move(m.tets);
  mesh.neighbours = std::move(m.neighbours);
  mesh.grain.resize(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    mesh.grain[t] = static_cast<std::int32_t>(std::lround(m.attributes[t])) - 1;  // attribute id + 1; pore 0
  return mesh;
}

}  // namespace vitrify
