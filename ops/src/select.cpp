#include "ops/select.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "store/base/json_text.h"
#include "store/spatial/surfel_kdtree.h"

namespace hv {
namespace {

// Even-odd rule point-in-polygon.
bool inside(const std::vector<Eigen::Vector2d>& poly, double x, double y) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > y) != (b.y() > y) && x < (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

}  // namespace

const std::vector<std::pair<std::string, SelectMode>>& select_mode_names() {
  static const std::vector<std::pair<std::string, SelectMode>> names = {
      {"replace", SelectMode::kReplace},
      {"add", SelectMode::kAdd},
      {"difference", SelectMode::kDifference},
      {"intersection", SelectMode::kIntersection}};
  return names;
}

bool parse_select_mode(const std::string& name, SelectMode* out) {
  for (const auto& [n, mode] : select_mode_names()) {
    if (n == name) {
      *out = mode;
      return true;
    }
  }
  return false;
}

ScreenRegion::ScreenRegion(Camera camera, std::vector<Eigen::Vector2d> polygon, int first, int last,
                           double fps)
    : camera_(std::move(camera)),
      polygon_(std::move(polygon)),
      t0_((first - 0.5) / fps),
      t1_((last + 0.5) / fps) {}

ScreenRegion ScreenRegion::marquee(const Camera& camera, double x0, double y0, double x1, double y1,
                                   int first, int last, double fps) {
  return ScreenRegion(camera, {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, first, last, fps);
}

bool ScreenRegion::contains(const Hypersurfel& s) const {
  if (s.t < t0_ || s.t > t1_) return false;
  double u, v, z;
  // Extruded through the camera: every depth along the region's rays, hidden ones too.
  if (!camera_.project(Eigen::Vector3d(s.position[0], s.position[1], s.position[2]), &u, &v, &z))
    return false;
  return inside(polygon_, u, camera_.row_of_v(v));
}

bool ScreenRegion::may_touch(const Bounds4& b) const { return !(b.hi[3] < t0_ || b.lo[3] > t1_); }

MaskRegion::MaskRegion(Camera camera, int first, std::vector<std::vector<uint64_t>> masks,
                       double fps)
    : camera_(std::move(camera)), first_(first), masks_(std::move(masks)), fps_(fps) {}

bool MaskRegion::contains(const Hypersurfel& s) const {
  const long k =
      std::lround(s.t * fps_) - first_;  // the sample's frame, as ingest wrote t = f / fps
  if (k < 0 || k >= static_cast<long>(masks_.size())) return false;
  double u, v, z;
  if (!camera_.project(Eigen::Vector3d(s.position[0], s.position[1], s.position[2]), &u, &v, &z))
    return false;
  const long x = std::lround(u),
             y = std::lround(camera_.row_of_v(v));  // the pixel whose centre is nearest
  if (x < 0 || y < 0 || x >= camera_.width || y >= camera_.height) return false;
  const size_t i = static_cast<size_t>(y) * camera_.width + x;
  return (masks_[k][i / 64] >> (i % 64)) & 1u;
}

bool MaskRegion::may_touch(const Bounds4& b) const {
  return !(b.hi[3] < (first_ - 0.5) / fps_ ||
           b.lo[3] > (first_ + static_cast<double>(masks_.size()) - 0.5) / fps_);
}

SphereRegion::SphereRegion(std::vector<BrushDab> dabs, double radius, double fps)
    : dabs_(std::move(dabs)), by_frame_(dabs_.size()), radius_(radius), fps_(fps) {
  for (const BrushDab& d : dabs_) strokes_ = std::max(strokes_, d.stroke + 1);
  std::iota(by_frame_.begin(), by_frame_.end(), uint32_t{0});
  std::stable_sort(by_frame_.begin(), by_frame_.end(),
                   [&](uint32_t a, uint32_t b) { return dabs_[a].frame < dabs_[b].frame; });
  if (!(radius_ > 0) || !std::isfinite(radius_)) return;
  // Each dab goes into every cell its sphere meets (a little widened, so rounding in the
  // containment test cannot reach a cell it is not in): 8 cells, at most 27.
  struct Entry {
    Cell key;
    uint32_t dab;
  };
  std::vector<Entry> entries;
  const double reach = radius_ * (1 + 1e-6);
  for (uint32_t i = 0; i < dabs_.size(); ++i) {
    const BrushDab& d = dabs_[i];
    const double lo[3] = {d.centre.x() - reach, d.centre.y() - reach, d.centre.z() - reach};
    const double hi[3] = {d.centre.x() + reach, d.centre.y() + reach, d.centre.z() + reach};
    Cell a, b;
    if (!cell_of(d.frame, lo, &a) || !cell_of(d.frame, hi, &b)) continue;  // holds no finite point
    for (int64_t x = a.x; x <= b.x; ++x) {
      for (int64_t y = a.y; y <= b.y; ++y) {
        for (int64_t z = a.z; z <= b.z; ++z)
          entries.push_back(Entry{Cell{a.frame, x, y, z, 0, 0}, i});
      }
    }
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.key.key() != b.key.key() ? a.key.key() < b.key.key() : a.dab < b.dab;
  });
  for (const Entry& e : entries) {
    if (cells_.empty() || cells_.back().key() != e.key.key()) {
      cells_.push_back(e.key);
      cells_.back().first = static_cast<uint32_t>(cell_dabs_.size());
    }
    ++cells_.back().count;
    cell_dabs_.push_back(e.dab);
  }
}

bool SphereRegion::cell_of(int frame, const double* p, Cell* c) const {
  const double side = 2 * radius_, lim = 1e15;
  double q[3];
  for (int a = 0; a < 3; ++a) {
    q[a] = std::floor(p[a] / side);
    if (!(std::abs(q[a]) < lim)) return false;
  }
  *c = Cell{
      frame, static_cast<int64_t>(q[0]), static_cast<int64_t>(q[1]), static_cast<int64_t>(q[2]), 0,
      0};
  return true;
}

bool SphereRegion::contains(const Hypersurfel& s) const { return stroke_of(s) >= 0; }

int SphereRegion::stroke_of(const Hypersurfel& s) const {
  const int frame = static_cast<int>(std::lround(s.t * fps_));
  const Eigen::Vector3d p(s.position[0], s.position[1], s.position[2]);
  // The first dab of the sample's frame, in input order, whose sphere holds it: the
  // frame's dabs alone (a graph cut asks this of every ROI node, and strokes across a
  // sequence hold hundreds of dabs).
  if (!cells_.empty()) {
    Cell c;
    if (!cell_of(frame, p.data(), &c)) return -1;
    auto it = std::lower_bound(cells_.begin(), cells_.end(), c,
                               [](const Cell& a, const Cell& b) { return a.key() < b.key(); });
    if (it == cells_.end() || it->key() != c.key()) return -1;
    for (uint32_t k = it->first; k < it->first + it->count; ++k) {
      const BrushDab& d = dabs_[cell_dabs_[k]];
      if ((p - d.centre).squaredNorm() <= radius_ * radius_) return d.stroke;
    }
    return -1;
  }
  auto first = std::lower_bound(by_frame_.begin(), by_frame_.end(), frame,
                                [&](uint32_t i, int f) { return dabs_[i].frame < f; });
  for (auto it = first; it != by_frame_.end() && dabs_[*it].frame == frame; ++it) {
    const BrushDab& d = dabs_[*it];
    if ((p - d.centre).squaredNorm() <= radius_ * radius_) return d.stroke;
  }
  return -1;
}

void Region::mark(const std::vector<Hypersurfel>& tile, double, std::vector<uint8_t>* hit) const {
  for (size_t i = 0; i < tile.size(); ++i) (*hit)[i] = contains(tile[i]) ? 1 : 0;
}

void SphereRegion::mark(const std::vector<Hypersurfel>& tile, double fps,
                        std::vector<uint8_t>* hit) const {
  // The brush: kd-tree radius queries around every dab centre (Sect. 4.1, 6).
  SurfelCloud cloud{tile};
  SurfelKdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  std::vector<std::pair<uint32_t, float>> found;
  nanoflann::SearchParams params;
  params.sorted = false;
  const float r2 = static_cast<float>(radius_ * radius_);
  for (const BrushDab& d : dabs_) {
    const float c[3] = {static_cast<float>(d.centre.x()), static_cast<float>(d.centre.y()),
                        static_cast<float>(d.centre.z())};
    found.clear();
    tree.radiusSearch(c, r2, found, params);
    for (const auto& [i, dist2] : found) {
      if (std::lround(tile[i].t * fps) == d.frame) (*hit)[i] = 1;
    }
  }
}

bool SphereRegion::may_touch(const Bounds4& b) const {
  for (const BrushDab& d : dabs_) {
    const double t = d.frame / fps_;
    if (t < b.lo[3] - 0.5 / fps_ || t > b.hi[3] + 0.5 / fps_) continue;
    double dist2 = 0;  // sphere-box distance
    for (int i = 0; i < 3; ++i) {
      const double c =
          std::clamp(d.centre[i], static_cast<double>(b.lo[i]), static_cast<double>(b.hi[i]));
      dist2 += (c - d.centre[i]) * (c - d.centre[i]);
    }
    if (dist2 <= radius_ * radius_) return true;
  }
  return false;
}

namespace {

// The length of the UTF-8 character starting at s[i] (1 to 4), or 0 if it is not one.
size_t utf8_length(const std::string& s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
  if (n == 0 || i + n > s.size() || (n == 2 && c < 0xc2)) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(i + k) >> 6) != 0x2) return 0;
  }
  if (n == 3 && c == 0xe0 && b(i + 1) < 0xa0) return 0;   // overlong
  if (n == 3 && c == 0xed && b(i + 1) >= 0xa0) return 0;  // surrogates
  if (n == 4 && ((c == 0xf0 && b(i + 1) < 0x90) || c > 0xf4 || (c == 0xf4 && b(i + 1) >= 0x90)))
    return 0;
  return n;
}

}  // namespace

Status check_selection_name(const std::string& name) {
  std::string shown = name.size() > 48 ? name.substr(0, 48) : name;
  shown = json_quoted(shown) +
          (shown.size() < name.size() ? "..." : "");  // a cut character shows as U+FFFD
  const auto bad = [&](const std::string& why) {
    return Status::invalid_argument(shown + " is not a selection name: " + why);
  };
  if (name.empty()) return bad("it is empty");
  if (name.size() > 255)
    return bad("it is " + std::to_string(name.size()) + " bytes long (at most 255)");
  for (size_t i = 0; i < name.size();) {
    const size_t n = utf8_length(name, i);
    if (n == 0) return bad("byte " + std::to_string(i) + " is not UTF-8");
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (n == 1 && (c < 0x20 || c == 0x7f))
      return bad("it holds a control character (byte " + std::to_string(i) + ")");
    if (n == 2 && c == 0xc2 && static_cast<unsigned char>(name[i + 1]) < 0xa0) {
      return bad("it holds a control character (byte " + std::to_string(i) + ")");
    }
    i += n;
  }
  return Status::ok();
}

Status add_selection_name(std::map<std::string, SelectionInfo>* table, const std::string& name) {
  if (table->count(name)) return Status::ok();
  HV_RETURN_IF_ERROR(check_selection_name(name));
  uint32_t used = 0;
  for (const auto& [n, info] : *table) used |= 1u << info.bit;
  int bit = 0;
  while (bit < 32 && (used >> bit & 1u)) ++bit;
  if (bit == 32)
    return Status::invalid_argument("selection '" + name + "': all 32 selection bits are in use");
  (*table)[name] = SelectionInfo{bit, 0};
  return Status::ok();
}

Status selection_mask(const Store& store, const std::string& name, uint32_t* mask) {
  auto it = store.selections().find(name);
  if (it == store.selections().end()) {
    std::string known;
    for (const auto& [n, info] : store.selections()) known += (known.empty() ? "" : ", ") + n;
    return Status::invalid_argument("no selection '" + name + "' in " + store.path() +
                                    (known.empty() ? " (it has none)" : " (it has " + known + ")"));
  }
  *mask = 1u << it->second.bit;
  return Status::ok();
}

Status apply_selection(Store* store, const std::string& name, const Region& region, SelectMode mode,
                       SelectStats* stats, const TileProgress& progress) {
  std::unique_ptr<SelectionEdit> edit;
  HV_RETURN_IF_ERROR(SelectionEdit::begin(store, name, mode, &edit));
  HV_RETURN_IF_ERROR(edit->apply(region, std::numeric_limits<int32_t>::min(),
                                 std::numeric_limits<int32_t>::max(), progress));
  return edit->commit(stats);
}

SelectionEdit::SelectionEdit(Store* store, std::map<std::string, SelectionInfo> table,
                             std::string name, SelectMode mode)
    : store_(store),
      table_(std::move(table)),
      name_(std::move(name)),
      mode_(mode),
      mask_(1u << table_[name_].bit) {}

SelectionEdit::~SelectionEdit() = default;  // txn_ aborts an edit never committed

Status SelectionEdit::begin(Store* store, const std::string& name, SelectMode mode,
                            std::unique_ptr<SelectionEdit>* out) {
  std::map<std::string, SelectionInfo> sel = store->selections();
  HV_RETURN_IF_ERROR(add_selection_name(&sel, name));
  // A selection killed half-way left its transaction pending: it is forgotten, not resumed
  // (the job recomputes the whole selection).
  if (store->pending_txn() && store->pending_txn()->kind == "select")
    HV_RETURN_IF_ERROR(store->abort_txn());
  Store::Txn txn;
  HV_RETURN_IF_ERROR(store->begin("select", json_text({{"selection", name}}), &txn));
  out->reset(new SelectionEdit(store, std::move(sel), name, mode));
  (*out)->txn_ = std::move(txn);
  return Status::ok();
}

Status SelectionEdit::apply(const Region& region, int32_t t_lo, int32_t t_hi,
                            const TileProgress& progress) {
  const bool touches_outside = mode_ == SelectMode::kReplace || mode_ == SelectMode::kIntersection;
  std::vector<std::pair<TileKey, bool>>
      work;  // the tiles to rewrite; whether the region may touch them
  for (const TileKey& k : store_->tile_keys_in_cells(t_lo, t_hi)) {
    if (!done_.insert(k).second) continue;
    const TileMeta* meta = store_->tile_meta(k);
    const bool touched = region.may_touch(meta->bounds);
    // Outside the region only samples with the bit change (replace, intersection clear it).
    if (!touched && (!touches_outside || !(meta->selection_bits & mask_))) continue;
    work.emplace_back(k, touched);
  }
  for (size_t i = 0; i < work.size(); ++i) {
    HV_RETURN_IF_ERROR(apply_tile(work[i].first, work[i].second ? &region : nullptr));
    if (progress) progress(i + 1, work.size());
  }
  return Status::ok();
}

Status SelectionEdit::apply_tile(const TileKey& k, const Region* region) {
  TileCache::Handle h;
  HV_RETURN_IF_ERROR(store_->read_tile(k, &h));
  ++stats_.tiles_visited;
  const std::vector<Hypersurfel>& in = h.tile().surfels;
  std::vector<uint8_t> hit(in.size(), 0);
  if (region) region->mark(in, store_->options().grid.fps, &hit);
  std::vector<Hypersurfel> out(in);
  bool changed = false;
  for (size_t i = 0; i < out.size(); ++i) {
    const bool was = (out[i].selection & mask_) != 0;
    bool now = was;
    switch (mode_) {
      case SelectMode::kReplace:
        now = hit[i];
        break;
      case SelectMode::kAdd:
        now = was || hit[i];
        break;
      case SelectMode::kDifference:
        now = was && !hit[i];
        break;
      case SelectMode::kIntersection:
        now = was && hit[i];
        break;
    }
    stats_.samples_in_region += hit[i];
    if (now != was) {
      changed = true;
      out[i].selection ^= mask_;
      delta_ += now ? 1 : -1;
    }
  }
  if (!changed) return Status::ok();
  // Rewrite the tile as one block per frame, as ingest lays it out.
  HV_RETURN_IF_ERROR(store_->replace_tile(k));
  const StoreOptions& so = store_->options();
  for (size_t a = 0; a < out.size();) {
    size_t b = a;
    while (b < out.size() && out[b].t == out[a].t) ++b;
    HV_RETURN_IF_ERROR(store_->append_block(encode_tile_block(
        so.grid, so.codec, so.zstd_level, k, out.data() + a, b - a, store_->rig())));
    a = b;
  }
  ++stats_.tiles_rewritten;
  return Status::ok();
}

Status SelectionEdit::commit(SelectStats* stats) {
  if (mode_ == SelectMode::kReplace || mode_ == SelectMode::kIntersection) {
    for (const TileKey& k : store_->tile_keys()) {
      if (!(store_->tile_meta(k)->selection_bits & mask_)) continue;  // nothing to clear
      if (done_.insert(k).second) HV_RETURN_IF_ERROR(apply_tile(k, nullptr));
    }
  }
  SelectionInfo& info = table_[name_];
  info.count = static_cast<uint64_t>(static_cast<int64_t>(info.count) + delta_);
  stats_.selected = info.count;
  HV_RETURN_IF_ERROR(store_->set_selections(table_));
  HV_RETURN_IF_ERROR(txn_.commit());
  if (stats) *stats = stats_;
  return Status::ok();
}

Status rename_selection(Store* store, const std::string& from, const std::string& to) {
  HV_RETURN_IF_ERROR(check_selection_name(to));
  std::map<std::string, SelectionInfo> table = store->selections();
  auto it = table.find(from);
  if (it == table.end()) {
    uint32_t mask = 0;
    return selection_mask(*store, from, &mask);  // the error that lists the known ones
  }
  if (table.count(to))
    return Status::invalid_argument("the store has a selection '" + to + "' already");
  Store::Txn txn;  // aborted unless committed
  HV_RETURN_IF_ERROR(store->begin("select", "", &txn));
  table[to] = it->second;
  table.erase(from);
  HV_RETURN_IF_ERROR(store->set_selections(table));
  return txn.commit();
}

}  // namespace hv
