// Files that matter are written atomically (temp file, fsync, rename), and checkpoints carry a
// magic, a version, their size and a checksum, so that a truncated or corrupted file is an error
// that says so instead of a crash or a silently wrong resume.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hilorl {

void write_file_atomic(const std::string& path, const void* data, size_t size);
void write_file_atomic(const std::string& path, const std::string& text);
std::vector<uint8_t> read_file(const std::string& path);

// A checksummed container around a payload.
std::vector<uint8_t> seal_checkpoint(const std::vector<uint8_t>& payload);
// The payload of a sealed checkpoint; errors name `path` and say what is wrong.
std::vector<uint8_t> open_checkpoint(const std::vector<uint8_t>& file, const std::string& path);

}  // namespace hilorl
