#include "hilorl/core/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "hilorl/core/error.hpp"
#include "hilorl/cpp/serial.hpp"

namespace hilorl {

namespace {
constexpr char kMagic[8] = {'H', 'L', 'R', 'C', 'K', 'P', 'T', '1'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeader = 8 + 4 + 8, kTrailer = 8;
}  // namespace

void write_file_atomic(const std::string& path, const void* data, size_t size) {
  namespace fs = std::filesystem;
  fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  std::string tmp = path + ".tmp";
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error("cannot write " + tmp + ": " + std::strerror(errno));
  const char* p = static_cast<const char*>(data);
  size_t left = size;
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      int e = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error("cannot write " + tmp + ": " + std::strerror(e));
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw Error("cannot flush " + tmp + ": " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw Error("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
  // Make the rename itself durable.
  std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";
  int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void write_file_atomic(const std::string& path, const std::string& text) { write_file_atomic(path, text.data(), text.size()); }

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error("cannot read " + path + ": " + std::strerror(errno));
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

std::vector<uint8_t> seal_checkpoint(const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> out(kHeader + payload.size() + kTrailer);
  std::memcpy(out.data(), kMagic, 8);
  std::memcpy(out.data() + 8, &kVersion, 4);
  uint64_t n = payload.size();
  std::memcpy(out.data() + 12, &n, 8);
  if (n) std::memcpy(out.data() + kHeader, payload.data(), n);
  uint64_t sum = hilorl::sdk::fnv1a(payload.data(), payload.size());
  std::memcpy(out.data() + kHeader + n, &sum, 8);
  return out;
}

std::vector<uint8_t> open_checkpoint(const std::vector<uint8_t>& file, const std::string& path) {
  if (file.size() < kHeader + kTrailer || std::memcmp(file.data(), kMagic, 8) != 0)
    throw Error(path + ": not a hilorl checkpoint (bad magic or too short: " + std::to_string(file.size()) + " bytes)", HLR_ERR_CORRUPT);
  uint32_t version;
  std::memcpy(&version, file.data() + 8, 4);
  if (version != kVersion)
    throw Error(path + ": checkpoint format version " + std::to_string(version) + " is not supported (expected " +
                std::to_string(kVersion) + ")", HLR_ERR_CORRUPT);
  uint64_t n;
  std::memcpy(&n, file.data() + 12, 8);
  if (n != file.size() - kHeader - kTrailer)
    throw Error(path + ": checkpoint is truncated (header says " + std::to_string(n) + " payload bytes, file has " +
                std::to_string(file.size() - kHeader - kTrailer) + ")", HLR_ERR_CORRUPT);
  uint64_t sum;
  std::memcpy(&sum, file.data() + kHeader + n, 8);
  if (sum != hilorl::sdk::fnv1a(file.data() + kHeader, n)) throw Error(path + ": checkpoint is corrupted (checksum mismatch)", HLR_ERR_CORRUPT);
  return std::vector<uint8_t>(file.begin() + kHeader, file.begin() + kHeader + n);
}

}  // namespace hilorl
