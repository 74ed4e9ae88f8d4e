#include "components/mapping/octomap_io.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

namespace sage::mapping {

using common::Error;
using common::Result;
using common::Status;
using Eigen::Vector3i;

namespace {

// First line of every .bt file (octomap::AbstractOccupancyOcTree::binaryFileHeader).
constexpr std::string_view kBtHeader = "# Octomap OcTree binary file";
// First line of .ot (full) files, for a clearer error.
constexpr std::string_view kOtHeader = "# Octomap OcTree file";

constexpr uint8_t kCodeEmpty = 0;  // == VoxelState::kUnknown
constexpr uint8_t kCodeFree = 1;   // == VoxelState::kFree
constexpr uint8_t kCodeOcc = 2;    // == VoxelState::kOccupied
constexpr uint8_t kCodeMixed = 3;
static_assert(static_cast<uint8_t>(VoxelState::kUnknown) == kCodeEmpty &&
              static_cast<uint8_t>(VoxelState::kFree) == kCodeFree &&
              static_cast<uint8_t>(VoxelState::kOccupied) == kCodeOcc);

// One level of the occupancy pyramid over the map's key range: cell c at level L covers
// keys [c * 2^L, (c + 1) * 2^L) per axis. Codes: empty (all unknown or outside the map),
// uniformly free, uniformly occupied, mixed.
struct Level {
  Vector3i lo = Vector3i::Zero();  // first cell
  Vector3i n = Vector3i::Zero();   // cells per axis
  std::vector<uint8_t> code;       // x fastest; level 0 uses the map's state array
};

class Encoder {
 public:
  Encoder(const VoxelMap& map, const Vector3i& k0) : map_(map) {
    levels_.resize(kOctomapTreeDepth + 1);
    levels_[0].lo = k0;
    levels_[0].n = map.dims();
    for (int L = 1; L <= kOctomapTreeDepth; ++L) build(L);
  }

  // Appends the stream of the tree below the root (the root is always an inner node).
  void write(OctomapBinary& out) {
    if (code(kOctomapTreeDepth, Vector3i::Zero()) == kCodeEmpty) return;
    out.node_count = 1;
    write_node(kOctomapTreeDepth, Vector3i::Zero(), out);
  }

 private:
  uint8_t code(int L, const Vector3i& c) const {
    const Level& l = levels_[static_cast<size_t>(L)];
    const Vector3i r = c - l.lo;
    if ((r.array() < 0).any() || (r.array() >= l.n.array()).any()) return kCodeEmpty;
    const size_t i =
        static_cast<size_t>(r.x()) +
        static_cast<size_t>(l.n.x()) * (static_cast<size_t>(r.y()) +
                                        static_cast<size_t>(l.n.y()) * static_cast<size_t>(r.z()));
    return L == 0 ? map_.state_data()[i] : l.code[i];
  }

  void build(int L) {
    const Level& below = levels_[static_cast<size_t>(L - 1)];
    Level& l = levels_[static_cast<size_t>(L)];
    l.lo = below.lo.unaryExpr([](int v) { return v >> 1; });
    const Vector3i hi =
        (below.lo + below.n - Vector3i::Ones()).unaryExpr([](int v) { return v >> 1; });
    l.n = hi - l.lo + Vector3i::Ones();
    l.code.assign(static_cast<size_t>(l.n.prod()), kCodeEmpty);
    size_t i = 0;
    for (int z = 0; z < l.n.z(); ++z) {
      for (int y = 0; y < l.n.y(); ++y) {
        for (int x = 0; x < l.n.x(); ++x, ++i) {
          const Vector3i c = l.lo + Vector3i(x, y, z);
          const uint8_t first = code(L - 1, 2 * c);
          uint8_t result = first == kCodeMixed ? kCodeMixed : first;
          for (int k = 1; k < 8 && result != kCodeMixed; ++k) {
            if (code(L - 1, 2 * c + Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1)) != first) {
              result = kCodeMixed;
            }
          }
          l.code[i] = result;
        }
      }
    }
  }

  // Node at level L (its children are at L - 1): two bytes of 2-bit child codes
  // (child k = x bit 0, y bit 1, z bit 2, as octomap::computeChildIdx; bit 2k of the pair
  // = "free or inner", bit 2k + 1 = "occupied or inner"), then the inner children in order.
  void write_node(int L, const Vector3i& c, OctomapBinary& out) {
    std::array<uint8_t, 8> child{};
    uint8_t bytes[2] = {0, 0};
    for (int k = 0; k < 8; ++k) {
      child[static_cast<size_t>(k)] =
          code(L - 1, 2 * c + Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1));
      const int shift = 2 * (k & 3);
      uint8_t bits = 0;
      switch (child[static_cast<size_t>(k)]) {
        case kCodeFree:
          bits = 1;
          ++out.free_leaves;
          break;
        case kCodeOcc:
          bits = 2;
          ++out.occupied_leaves;
          break;
        case kCodeMixed:
          bits = 3;
          break;
        default:
          break;
      }
      if (bits) ++out.node_count;
      bytes[k >> 2] = static_cast<uint8_t>(bytes[k >> 2] | (bits << shift));
    }
    out.data.push_back(static_cast<char>(bytes[0]));
    out.data.push_back(static_cast<char>(bytes[1]));
    for (int k = 0; k < 8; ++k) {
      if (child[static_cast<size_t>(k)] == kCodeMixed) {
        write_node(L - 1, 2 * c + Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1), out);
      }
    }
  }

  const VoxelMap& map_;
  std::vector<Level> levels_;
};

// A leaf of a parsed tree: the cube of 2^level keys per axis starting at `key`.
struct Leaf {
  std::array<int32_t, 3> key;
  int32_t level;
  VoxelState state;
};

class Decoder {
 public:
  explicit Decoder(std::string_view data) : data_(data) {}

  Status parse(std::vector<Leaf>& leaves, uint64_t& node_count) {
    node_count = 0;
    if (data_.empty()) return common::ok_status();
    node_count = 1;
    if (Status s = parse_node(0, {0, 0, 0}, leaves, node_count); !s.ok()) return s;
    if (pos_ != data_.size()) {
      return Error{"corrupt OctoMap data: " + std::to_string(data_.size() - pos_) +
                   " bytes after the end of the tree"};
    }
    return common::ok_status();
  }

 private:
  // Node at `depth` (root 0) whose cube starts at `base`.
  Status parse_node(int depth, const std::array<int32_t, 3>& base, std::vector<Leaf>& leaves,
                    uint64_t& node_count) {
    if (pos_ + 2 > data_.size()) {
      return Error{"truncated OctoMap data: node at depth " + std::to_string(depth) +
                   " needs 2 bytes at offset " + std::to_string(pos_) + ", data has " +
                   std::to_string(data_.size())};
    }
    const uint8_t bytes[2] = {static_cast<uint8_t>(data_[pos_]),
                              static_cast<uint8_t>(data_[pos_ + 1])};
    pos_ += 2;
    const int32_t half = 1 << (kOctomapTreeDepth - depth - 1);  // child cube edge, keys
    std::array<std::array<int32_t, 3>, 8> child_base;
    std::array<bool, 8> inner{};
    for (int k = 0; k < 8; ++k) {
      const int bits = (bytes[k >> 2] >> (2 * (k & 3))) & 3;
      child_base[static_cast<size_t>(k)] = {base[0] + (k & 1) * half,
                                            base[1] + ((k >> 1) & 1) * half,
                                            base[2] + ((k >> 2) & 1) * half};
      if (bits == 0) continue;
      ++node_count;
      if (bits == 3) {
        if (depth + 1 >= kOctomapTreeDepth) {
          return Error{"corrupt OctoMap data: inner node below the finest level (offset " +
                       std::to_string(pos_ - 2) + ")"};
        }
        inner[static_cast<size_t>(k)] = true;
        continue;
      }
      leaves.push_back(Leaf{child_base[static_cast<size_t>(k)], kOctomapTreeDepth - depth - 1,
                            bits == 1 ? VoxelState::kFree : VoxelState::kOccupied});
    }
    for (int k = 0; k < 8; ++k) {
      if (!inner[static_cast<size_t>(k)]) continue;
      if (Status s = parse_node(depth + 1, child_base[static_cast<size_t>(k)], leaves, node_count);
          !s.ok()) {
        return s;
      }
    }
    return common::ok_status();
  }

  std::string_view data_;
  size_t pos_ = 0;
};

std::string format_resolution(double res) {
  std::ostringstream s;  // default stream formatting, as OctoMap writes "res"
  s << res;
  return s.str();
}

}  // namespace

Result<Vector3i> octomap_key_offset(const VoxelMap& map) {
  const Eigen::Vector3d c0 = map.center_of(Vector3i::Zero());
  Vector3i k0;
  for (int a = 0; a < 3; ++a) {
    const double k = std::floor(c0[a] / map.resolution_m() + 1e-6) + kOctomapKeyCenter;
    const double k_last = k + map.dims()[a] - 1;
    if (!(k >= 0.0) || !(k_last <= 65535.0)) {
      return Error{"task box " + common::to_string(map.config().box_min_m) + " - " +
                   common::to_string(map.config().box_max_m) + " exceeds OctoMap's key range (+-" +
                   std::to_string(map.resolution_m() * kOctomapKeyCenter) + " m at " +
                   std::to_string(map.resolution_m()) + " m)"};
    }
    k0[a] = static_cast<int>(k);
  }
  return k0;
}

Result<OctomapBinary> to_octomap_binary(const VoxelMap& map) {
  Result<Vector3i> k0 = octomap_key_offset(map);
  if (!k0.ok()) return Error{"OctoMap export: " + k0.error().message};
  OctomapBinary out;
  out.resolution_m = map.resolution_m();
  Encoder(map, k0.value()).write(out);
  return out;
}

Status export_bt(const VoxelMap& map, const std::string& path) {
  Result<OctomapBinary> bin = to_octomap_binary(map);
  if (!bin.ok()) return bin.error();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Error{"export_bt: cannot open '" + tmp + "' for writing"};
    // The header of octomap::AbstractOccupancyOcTree::writeBinaryConst.
    f << kBtHeader << "\n"
      << "# (feel free to add / change comments, but leave the first line as it is!)\n#\n"
      << "id " << bin->id << "\n"
      << "size " << bin->node_count << "\n"
      << "res " << format_resolution(bin->resolution_m) << "\n"
      << "data\n";
    f.write(bin->data.data(), static_cast<std::streamsize>(bin->data.size()));
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      return Error{"export_bt: writing '" + tmp + "' failed"};
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Error{"export_bt: cannot rename '" + tmp + "' to '" + path + "'"};
  }
  return common::ok_status();
}

Result<std::vector<OctomapLeafBox>> octomap_leaf_boxes(std::string_view data, double resolution_m) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m)) {
    return Error{"OctoMap resolution " + std::to_string(resolution_m) + " m"};
  }
  std::vector<Leaf> leaves;
  uint64_t nodes = 0;
  if (Status s = Decoder(data).parse(leaves, nodes); !s.ok()) return s.error();
  std::vector<OctomapLeafBox> out;
  out.reserve(leaves.size());
  for (const Leaf& leaf : leaves) {
    OctomapLeafBox b;
    const double size = resolution_m * static_cast<double>(1 << leaf.level);
    for (int a = 0; a < 3; ++a) {
      b.min_m[a] = (leaf.key[static_cast<size_t>(a)] - kOctomapKeyCenter) * resolution_m;
      b.max_m[a] = b.min_m[a] + size;
    }
    b.occupied = leaf.state == VoxelState::kOccupied;
    out.push_back(b);
  }
  return out;
}

Status load_octomap_binary(std::string_view data, double resolution_m, VoxelMap& map,
                           OctomapLoadStats* stats, std::optional<uint64_t> expected_node_count) {
  if (!(std::abs(resolution_m - map.resolution_m()) <= 1e-5 * map.resolution_m())) {
    return Error{"OctoMap resolution " + std::to_string(resolution_m) +
                 " m differs from the map's " + std::to_string(map.resolution_m()) + " m"};
  }
  Result<Vector3i> k0r = octomap_key_offset(map);
  if (!k0r.ok()) return Error{"OctoMap import: " + k0r.error().message};
  std::vector<Leaf> leaves;
  uint64_t nodes = 0;
  if (Status s = Decoder(data).parse(leaves, nodes); !s.ok()) return s;
  if (expected_node_count && *expected_node_count != nodes) {
    return Error{"corrupt OctoMap data: header says " + std::to_string(*expected_node_count) +
                 " nodes, data has " + std::to_string(nodes)};
  }
  // Everything is valid: apply.
  OctomapLoadStats st;
  st.node_count = nodes;
  st.leaves = static_cast<int64_t>(leaves.size());
  const Vector3i k0 = k0r.value();
  const Vector3i last = map.dims() - Vector3i::Ones();
  for (const Leaf& leaf : leaves) {
    const int32_t size = 1 << leaf.level;
    VoxelBox box;
    bool clipped = false;
    for (int a = 0; a < 3; ++a) {
      const int32_t lo = leaf.key[static_cast<size_t>(a)] - k0[a];
      const int32_t hi = lo + size - 1;
      box.min[a] = std::max(lo, 0);
      box.max[a] = std::min(hi, last[a]);
      clipped = clipped || lo < 0 || hi > last[a];
    }
    if (box.empty()) {
      ++st.leaves_outside;
      continue;
    }
    st.leaves_clipped += clipped;
    st.voxels_set += box.voxel_count();
    map.set_state(box, leaf.state);
  }
  if (stats) *stats = st;
  return common::ok_status();
}

Status load_bt(const std::string& path, VoxelMap& map, OctomapLoadStats* stats) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{"load_bt: cannot open '" + path + "'"};
  std::ostringstream buf;
  buf << f.rdbuf();  // sets buf's failbit for an empty file, which is fine
  if (f.bad()) return Error{"load_bt: reading '" + path + "' failed"};
  const std::string file = buf.str();
  auto fail = [&](const std::string& what) { return Error{"load_bt '" + path + "': " + what}; };

  size_t pos = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= file.size()) return false;
    const size_t nl = file.find('\n', pos);
    if (nl == std::string::npos) return false;  // a header line always ends with '\n'
    line = std::string_view(file).substr(pos, nl - pos);
    pos = nl + 1;
    return true;
  };
  std::string_view line;
  if (!next_line(line) || line.substr(0, kBtHeader.size()) != kBtHeader) {
    if (file.compare(0, kOtHeader.size(), kOtHeader) == 0) {
      return fail("an .ot (full) OctoMap file; only binary .bt files are supported");
    }
    return fail("not an OctoMap .bt file (first line must start with '" + std::string(kBtHeader) +
                "')");
  }
  std::string id;
  std::optional<uint64_t> size;
  std::optional<double> res;
  bool data_found = false;
  while (!data_found && next_line(line)) {
    std::istringstream ls{std::string(line)};
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    if (key == "data") {
      data_found = true;
    } else if (key == "id") {
      ls >> id;
    } else if (key == "size") {
      uint64_t v = 0;
      if (!(ls >> v)) return fail("bad 'size' line '" + std::string(line) + "'");
      size = v;
    } else if (key == "res") {
      double v = 0.0;
      if (!(ls >> v) || !std::isfinite(v) || v <= 0.0) {
        return fail("bad 'res' line '" + std::string(line) + "'");
      }
      res = v;
    }  // other keywords are skipped, as OctoMap does
  }
  if (!data_found) return fail("truncated header (no 'data' line)");
  if (id != kOctomapTreeId) {
    return fail("tree id '" + id + "' is not '" + std::string(kOctomapTreeId) + "'");
  }
  if (!size) return fail("header has no 'size'");
  if (!res) return fail("header has no 'res'");
  Status s = load_octomap_binary(std::string_view(file).substr(pos), *res, map, stats, *size);
  if (!s.ok()) return fail(s.error().message);
  return common::ok_status();
}

}  // namespace sage::mapping
