// Manifest record framing and the torn-tail rule (store/src/manifest_log.h).
#include "store/src/manifest_log.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "store/src/coding.h"
#include "store/src/crc.h"

namespace hv {
namespace {

constexpr size_t kHeader = 8;

uint32_t crc_of(std::string_view s) { return crc32_of(s.data(), s.size()); }

bool all_zero(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c == 0; });
}

// A crash after the file grew but before its last pages were written leaves zeros:
// the payload is then a JSON prefix followed by zeros up to the end of the file.
bool is_prefix_then_zeros(std::string_view s) {
  size_t end = s.size();
  while (end > 0 && s[end - 1] == 0) --end;
  return end < s.size() && (end == 0 || is_json_prefix(s.substr(0, end)));
}

}  // namespace

bool is_json_prefix(std::string_view text) {
  if (text.empty()) return true;
  try {
    const nlohmann::json whole = nlohmann::json::parse(text.begin(), text.end());
    (void)whole;
    return false;  // complete: not a strict prefix
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports the 1-based byte where parsing stopped: one past the end means
    // the input ran out; anything earlier is a byte that no JSON text could hold.
    return e.byte == text.size() + 1;
  } catch (const nlohmann::json::exception&) {
    return false;  // whole tokens no record holds (a number out of range, 1E666): damage, not a
                   // prefix
  }
}

std::string frame_manifest_record(std::string_view payload) {
  std::string rec;
  put_fixed32(&rec, static_cast<uint32_t>(payload.size()));
  put_fixed32(&rec, crc_of(payload));
  rec.append(payload.data(), payload.size());
  return rec;
}

Status scan_manifest(const std::string& path, std::string_view data, ManifestScan* out) {
  *out = ManifestScan{};
  auto damaged = [&](uint64_t at, const std::string& what) {
    return Status::corruption(path + ": damaged at offset " + std::to_string(at) + ": " + what);
  };
  size_t pos = 0;
  while (pos < data.size()) {
    const std::string_view rest = data.substr(pos);
    auto torn = [&] {
      out->torn_offset = pos;
      out->torn_bytes = rest.size();
      return Status::ok();
    };
    if (all_zero(rest)) return torn();         // the file grew, its data never came
    if (rest.size() < kHeader) return torn();  // the header itself was cut short
    const uint32_t len = decode_fixed32(rest.data());
    const uint32_t crc = decode_fixed32(rest.data() + 4);
    const std::string_view avail = rest.substr(kHeader);
    if (len > avail.size()) {
      if (is_json_prefix(avail) || is_prefix_then_zeros(avail)) return torn();
      return damaged(pos,
                     "the record declares " + std::to_string(len) + " bytes but " +
                         std::to_string(avail.size()) +
                         " remain and they are not the start of one record (a damaged length)");
    }
    const std::string_view payload = avail.substr(0, len);
    const bool last = kHeader + len == rest.size();
    if (crc_of(payload) != crc) {
      if (last && is_prefix_then_zeros(payload)) return torn();
      return damaged(pos, "checksum mismatch in a " + std::to_string(len) + "-byte record");
    }
    if (payload.empty() || payload.front() != '{') {
      return damaged(pos, "the record is not a JSON object");
    }
    out->records.push_back(ManifestRecord{pos, payload, false});
    pos += kHeader + len;
  }
  return Status::ok();
}

namespace {

// A complete record at `pos` whose checksum holds and whose payload looks like one JSON
// object; its size, or 0.
size_t intact_record_at(std::string_view data, size_t pos) {
  if (data.size() - pos < kHeader + 2) return 0;
  const uint32_t len = decode_fixed32(data.data() + pos);
  if (len < 2 || len > data.size() - pos - kHeader) return 0;
  const std::string_view payload = data.substr(pos + kHeader, len);
  if (payload.front() != '{' || payload.back() != '}') return 0;  // cheap filter first
  if (crc_of(payload) != decode_fixed32(data.data() + pos + 4)) return 0;
  return kHeader + len;
}

}  // namespace

void salvage_manifest(std::string_view data, ManifestScan* out) {
  *out = ManifestScan{};
  size_t pos = 0;
  bool after_damage = false;
  while (pos < data.size()) {
    const size_t n = intact_record_at(data, pos);
    if (n) {
      out->records.push_back(
          ManifestRecord{pos, data.substr(pos + kHeader, n - kHeader), after_damage});
      after_damage = false;
      pos += n;
      continue;
    }
    // Not a record here: a torn tail if scan_manifest's rule says so, else damage.
    ManifestScan tail;
    if (scan_manifest("", data.substr(pos), &tail).is_ok() && tail.records.empty()) {
      out->torn_offset = pos;
      out->torn_bytes = data.size() - pos;
      return;
    }
    size_t next = pos + 1;
    while (next < data.size() && !intact_record_at(data, next)) ++next;
    out->damage.emplace_back(pos, next);
    after_damage = true;
    pos = next;
  }
}

}  // namespace hv
