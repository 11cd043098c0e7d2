#include "boodle/core/fs.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace boodle {
namespace {

Error os_error(const std::filesystem::path& path, const std::string& what) {
  return make_error(ErrorCode::kIo, path.string(), what + ": " + std::strerror(errno));
}

std::atomic<unsigned> g_temp_counter{0};  // only makes temp names unique; holds no state

}  // namespace

std::filesystem::path temp_path_beside(const std::filesystem::path& target) {
  const auto n = g_temp_counter.fetch_add(1);
  std::string name = ".tmp-" + target.stem().string() + "-" + std::to_string(::getpid()) + "-" +
                     std::to_string(n);
  // Keep the full extension chain (".nrrd", ".ply"): ITK picks writers by extension.
  const std::string filename = target.filename().string();
  const auto dot = filename.find('.');
  if (dot != std::string::npos && dot > 0) name += filename.substr(dot);
  return target.parent_path() / name;
}

Expected<void> fsync_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return os_error(path, "cannot open for fsync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return os_error(path, "fsync failed");
  return ok();
}

Expected<void> fsync_dir(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return os_error(dir, "cannot open folder for fsync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return os_error(dir, "fsync failed");
  return ok();
}

Expected<void> write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  const auto tmp = temp_path_beside(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return os_error(tmp, "cannot create file");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      auto err = os_error(tmp, "write failed");
      ::close(fd);
      std::filesystem::remove(tmp);
      return err;
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) {
    auto err = os_error(tmp, "fsync failed");
    ::close(fd);
    return err;
  }
  ::close(fd);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    return make_error(ErrorCode::kIo, path.string(), "rename failed: " + ec.message());
  }
  auto parent = path.parent_path();
  if (parent.empty()) parent = ".";
  return fsync_dir(parent);
}

Expected<std::string> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::kIo, path.string(), "cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace boodle
