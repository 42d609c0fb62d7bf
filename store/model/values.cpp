// to_string(), hashing and comparison of the data model's value types (store/model/grid.h,
// store/model/hypersurfel.h).
#include <cstring>
#include <sstream>

#include "store/base/hash.h"
#include "store/model/grid.h"
#include "store/model/hypersurfel.h"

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
    << ") n=(" << normal[0] << "," << normal[1] << "," << normal[2] << ") rgb=(" << int(colour[0])
    << "," << int(colour[1]) << "," << int(colour[2]) << ") cam=" << camera
    << " flags=" << int(flags) << " label=" << label << "}";
  return o.str();
}

uint64_t legacy_sample_id(const Hypersurfel& s) {
  return Fnv1a()
      .bytes(s.position, sizeof(s.position))
      .bytes(&s.t, sizeof(s.t))
      .bytes(&s.camera, sizeof(s.camera))
      .value();
}

bool operator==(const Hypersurfel& a, const Hypersurfel& b) {
  return std::memcmp(&a, &b, sizeof(Hypersurfel)) == 0;
}

}  // namespace hv
