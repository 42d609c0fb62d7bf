// to_string(), hashing and comparison of the store's value types.
#include <cstring>
#include <sstream>

#include "store/base/hash.h"
#include "store/grid.h"
#include "store/hypersurfel.h"
#include "store/store.h"

namespace hv {

uint64_t TileKey::hash() const {
  // Mix the four coordinates with distinct odd multipliers, then finalise (splitmix64).
  uint64_t h = static_cast<uint32_t>(x) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<uint32_t>(y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= static_cast<uint32_t>(z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
  h ^= static_cast<uint32_t>(t) * 0x27D4EB2F165667C5ull + (h << 6) + (h >> 2);
  h ^= h >> 30;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 27;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 31;
  return h;
}

std::string TileKey::to_string() const {
  std::ostringstream o;
  o << "tile(" << x << "," << y << "," << z << ",t" << t << ")";
  return o.str();
}

std::string Bounds4::to_string() const {
  if (empty()) return "[empty]";
  std::ostringstream o;
  o << "[" << lo[0] << "," << lo[1] << "," << lo[2] << ",t" << lo[3] << " .. " << hi[0] << ","
    << hi[1] << "," << hi[2] << ",t" << hi[3] << "]";
  return o.str();
}

std::string Hypersurfel::to_string() const {
  std::ostringstream o;
  o << "Hypersurfel{p=(" << position[0] << "," << position[1] << "," << position[2] << "," << t
    << ") n=(" << normal[0] << "," << normal[1] << "," << normal[2] << ") rgb=("
    << int(colour[0]) << "," << int(colour[1]) << "," << int(colour[2]) << ") cam=" << camera
    << " flags=" << int(flags) << " label=" << label << "}";
  return o.str();
}

uint64_t legacy_sample_id(const Hypersurfel& s) {
  return Fnv1a().bytes(s.position, sizeof(s.position)).bytes(&s.t, sizeof(s.t)).bytes(&s.camera, sizeof(s.camera)).value();
}

bool operator==(const Hypersurfel& a, const Hypersurfel& b) {
  return std::memcmp(&a, &b, sizeof(Hypersurfel)) == 0;
}

std::string StoreSummary::to_string() const {
  std::ostringstream o;
  o << "frames:          " << frames.size();
  if (!frames.empty()) o << " (" << *frames.begin() << ".." << *frames.rbegin() << ")";
  o << "\n";
  if (!frames.empty()) {
    o << "time range:      " << *frames.begin() / options.grid.fps << " .. "
      << *frames.rbegin() / options.grid.fps << " s at " << options.grid.fps << " fps\n";
  }
  o << "bounds:          " << bounds.to_string() << "\n"
    << "grid:            cell " << options.grid.cell_size << " units x "
    << options.grid.cell_frames << " frames, " << options.units_per_metre << " units/m\n"
    << "codec:           " << codec_name(options.codec) << " (zstd level " << options.zstd_level;
  const double err_mm = codec_position_error(options.grid, options.codec) / options.units_per_metre * 1e3;
  if (options.codec == TileCodec::kZstdQ16) o << "; positions to " << err_mm << " mm an axis";
  if (options.codec == TileCodec::kZstdLossy) o << "; positions to " << err_mm << " mm along the camera's axis";
  o << ")\n"
    << "tiles:           " << tiles << " (" << blocks << " blocks in " << segments
    << " segments)\n"
    << "hypersurfels:    " << hypersurfels << "\n"
    << "bytes on disk:   " << bytes_on_disk << "\n"
    << "bytes/surfel:    " << bytes_per_hypersurfel() << "\n";
  if (viewing != version) {
    o << "version:         " << viewing << " of " << version << " (an earlier version, read only)\n";
  } else {
    o << "version:         " << version << " (hv log lists them";
    if (oldest_version > 1) o << "; " << oldest_version << " is the oldest readable";
    o << ")\n";
  }
  if (history_bytes) {
    o << "history bytes:   " << history_bytes << " (held for earlier versions; hv compact frees them)\n";
  }
  if (!cameras.empty()) {
    o << "cameras:        ";
    for (const std::string& c : cameras) o << " " << c;
    o << " (the capture rig, recorded at ingest)\n";
  }
  for (const auto& [name, info] : selections) {
    o << "selection:       " << name << " (bit " << info.bit << "): " << info.count << " hypersurfels\n";
  }
  if (torn_tail_bytes) {
    o << "manifest:        " << torn_tail_bytes << " bytes at offset " << torn_tail_offset
      << " ignored: an append a crash interrupted\n";
  }
  if (has_pending) {
    o << "pending:         unfinished '" << pending.kind << "' (" << pending.frames_done.size()
      << " frames checkpointed, invisible until finished; resume with --resume)\n";
  }
  return o.str();
}

}  // namespace hv
