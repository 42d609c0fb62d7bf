// StoreSummary::to_string(): what `hv info` prints (store/store.h).
#include <sstream>

#include "store/store.h"

namespace hv {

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
    << "grid:            cell " << options.grid.cell_size << " units x " << options.grid.cell_frames
    << " frames, " << options.units_per_metre << " units/m\n"
    << "codec:           " << codec_name(options.codec) << " (zstd level " << options.zstd_level;
  const double err_mm =
      codec_position_error(options.grid, options.codec) / options.units_per_metre * 1e3;
  if (options.codec == TileCodec::kZstdQ16) o << "; positions to " << err_mm << " mm an axis";
  if (options.codec == TileCodec::kZstdLossy)
    o << "; positions to " << err_mm << " mm along the camera's axis";
  o << ")\n"
    << "tiles:           " << tiles << " (" << blocks << " blocks in " << segments << " segments)\n"
    << "hypersurfels:    " << hypersurfels << "\n"
    << "bytes on disk:   " << bytes_on_disk << "\n"
    << "bytes/surfel:    " << bytes_per_hypersurfel() << "\n";
  if (viewing != version) {
    o << "version:         " << viewing << " of " << version
      << " (an earlier version, read only)\n";
  } else {
    o << "version:         " << version << " (hv log lists them";
    if (oldest_version > 1) o << "; " << oldest_version << " is the oldest readable";
    o << ")\n";
  }
  if (history_bytes) {
    o << "history bytes:   " << history_bytes
      << " (held for earlier versions; hv compact frees them)\n";
  }
  if (!cameras.empty()) {
    o << "cameras:        ";
    for (const std::string& c : cameras) o << " " << c;
    o << " (the capture rig, recorded at ingest)\n";
  }
  for (const auto& [name, info] : selections) {
    o << "selection:       " << name << " (bit " << info.bit << "): " << info.count
      << " hypersurfels\n";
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
