// Store folder file names and their small fixed formats (store/src/store_files.h).
#include "store/src/store_files.h"

#include <algorithm>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <random>

#include "store/src/crc.h"

namespace hv {

bool parse_numbered(const std::string& name, const std::string& prefix, const std::string& suffix,
                    uint64_t* id) {
  if (name.size() <= prefix.size() + suffix.size()) return false;
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return false;
  const std::string digits =
      name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.empty() || digits.size() > 18 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  *id = std::stoull(digits);
  return true;
}

std::string segment_name(uint64_t id) {
  char name[40];
  std::snprintf(name, sizeof(name), "%06" PRIu64 ".hvseg", id);
  return name;
}

std::string manifest_name(uint64_t id) {
  char name[40];
  std::snprintf(name, sizeof(name), "MANIFEST-%06" PRIu64, id);
  return name;
}

namespace {
uint32_t crc_of(const std::string& s) { return crc32_of(s.data(), s.size()); }
}  // namespace

std::string encode_current(uint64_t manifest_id) {
  const std::string line = manifest_name(manifest_id);
  char crc[32];
  std::snprintf(crc, sizeof(crc), "crc32=%08x", crc_of(line));
  return line + "\n" + crc + "\n";
}

Status decode_current(const std::string& path, const std::string& text, uint64_t* manifest_id) {
  auto bad = [&](const std::string& why) {
    return Status::corruption(path + ": damaged: " + why + " (it should name the live manifest)");
  };
  const size_t nl = text.find('\n');
  const std::string line = text.substr(0, nl);
  const std::string rest = nl == std::string::npos ? "" : text.substr(nl + 1);
  if (!parse_numbered(line, "MANIFEST-", "", manifest_id))
    return bad("its first line is not MANIFEST-NNNNNN");
  if (rest.empty()) return Status::ok();  // a store written before CURRENT had a checksum
  char want[32];
  std::snprintf(want, sizeof(want), "crc32=%08x\n", crc_of(line));
  if (rest != want) return bad("its checksum line does not match its first line");
  return Status::ok();
}

std::string new_store_id() {
  std::random_device rd;
  std::mt19937_64 gen((static_cast<uint64_t>(rd()) << 32) ^ rd());
  char b[kStoreIdSize + 1];
  std::snprintf(b, sizeof(b), "%016" PRIx64, static_cast<uint64_t>(gen()));
  return b;
}

std::string segment_header(const std::string& store_id, uint64_t txn) {
  std::string h = std::string(kSegmentMagicV3, kSegmentMagicSize) + store_id;
  for (int i = 0; i < 8; ++i) h.push_back(static_cast<char>((txn >> (8 * i)) & 0xff));
  return h;
}

std::string segment_seal(uint64_t size_before) {
  std::string s = "HVSEAL02";
  for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((size_before >> (8 * i)) & 0xff));
  return s;
}

bool is_sealed(std::string_view tail, uint64_t file_size) {
  return file_size >= kSegmentSealSize && tail.size() == kSegmentSealSize &&
         tail == segment_seal(file_size - kSegmentSealSize);
}

Status parse_segment_header(const std::string& path, std::string_view head, std::string* store_id,
                            int64_t* txn) {
  store_id->clear();
  if (txn) *txn = -1;
  if (head.size() >= kSegmentMagicSize && head.substr(0, kSegmentMagicSize) == kSegmentMagicV1) {
    return Status::ok();
  }
  if (head.size() >= kSegmentHeaderMaxSize &&
      head.substr(0, kSegmentMagicSize) == kSegmentMagicV3) {
    *store_id = std::string(head.substr(kSegmentMagicSize, kStoreIdSize));
    uint64_t t = 0;
    for (int i = 0; i < 8; ++i) {
      t |= uint64_t{static_cast<unsigned char>(head[kSegmentMagicSize + kStoreIdSize + i])}
           << (8 * i);
    }
    if (t > static_cast<uint64_t>(INT64_MAX)) {
      return Status::corruption(path + ": damaged at offset 24: a transaction id beyond 2^63");
    }
    if (txn) *txn = static_cast<int64_t>(t);
    return Status::ok();
  }
  if (head.size() >= kSegmentMagicSize + kStoreIdSize &&
      head.substr(0, kSegmentMagicSize) == kSegmentMagicV2) {
    *store_id = std::string(head.substr(kSegmentMagicSize, kStoreIdSize));
    return Status::ok();
  }
  return Status::corruption(path + ": damaged at offset 0: not an hv segment (bad magic)");
}

Status read_segment_ends(Env* env, const std::string& file, SegmentEnds* out) {
  *out = SegmentEnds{};
  std::unique_ptr<RandomAccessFile> f;
  HV_RETURN_IF_ERROR(env->file_size(file, &out->size));
  HV_RETURN_IF_ERROR(env->new_random_access_file(file, &f));
  std::string head, tail;
  HV_RETURN_IF_ERROR(f->read(0, std::min<uint64_t>(out->size, kSegmentHeaderMaxSize), &head));
  HV_RETURN_IF_ERROR(parse_segment_header(file, head, &out->store_id, &out->txn));
  if (out->size >= kSegmentSealSize) {
    HV_RETURN_IF_ERROR(f->read(out->size - kSegmentSealSize, kSegmentSealSize, &tail));
    out->sealed = is_sealed(tail, out->size);
  }
  return Status::ok();
}

}  // namespace hv
