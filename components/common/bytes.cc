#include "components/common/bytes.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace sage::common {

uint64_t fnv1a64(std::string_view bytes) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

bool ByteReader::take(size_t n) {
  if (!ok_ || n > data_.size() - pos_) {
    ok_ = false;
    return false;
  }
  pos_ += n;
  return true;
}

bool ByteReader::take_n(uint64_t count, size_t size) {
  if (!ok_ || (size != 0 && count > (data_.size() - pos_) / size)) {
    ok_ = false;
    return false;
  }
  pos_ += static_cast<size_t>(count) * size;
  return true;
}

Status ByteReader::status() const {
  if (!ok_) return Error{"truncated or malformed data (a field runs past the end)"};
  return ok_status();
}

namespace {
constexpr size_t kMagic = 8;
constexpr size_t kHeader = kMagic + 4 + 8 + 8;
}  // namespace

std::string frame_file(std::string_view magic, uint32_t version, std::string_view payload) {
  std::string m(magic.substr(0, kMagic));
  m.resize(kMagic, '\0');
  ByteWriter w;
  w.u32(version);
  w.u64(payload.size());
  w.u64(fnv1a64(payload));
  return m + w.data() + std::string(payload);
}

Result<std::string> unframe_file(std::string_view file, std::string_view magic, uint32_t version) {
  std::string m(magic.substr(0, kMagic));
  m.resize(kMagic, '\0');
  const std::string name(magic);
  if (file.size() < kHeader || file.substr(0, kMagic) != m) {
    return Error{"not a " + name + " file"};
  }
  ByteReader r(file.substr(kMagic));
  const uint32_t v = r.u32();
  const uint64_t n = r.u64();
  const uint64_t sum = r.u64();
  if (v != version) {
    return Error{name + " version " + std::to_string(v) + " (this build reads version " +
                 std::to_string(version) + ")"};
  }
  if (n != file.size() - kHeader) {
    return Error{name + " truncated: " + std::to_string(file.size() - kHeader) + " of " +
                 std::to_string(n) + " payload bytes"};
  }
  const std::string_view payload = file.substr(kHeader);
  if (fnv1a64(payload) != sum) return Error{name + " corrupt: checksum mismatch"};
  return std::string(payload);
}

Status write_file_atomically(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Error{"cannot write " + tmp};
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) return Error{"cannot write " + tmp};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{"cannot rename " + tmp + " to " + path + ": " + ec.message()};
  return ok_status();
}

Result<std::string> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{"cannot read " + path};
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace sage::common
