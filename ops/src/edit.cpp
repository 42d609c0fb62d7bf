// Editing (ops/edit.h).
#include "ops/edit.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include "ops/select.h"

namespace hv {
namespace {

// Maps samples by a 4D affine map onto the store's frames, then by the animation of the
// frame each lands on.
class SampleMapper {
 public:
  SampleMapper(const Affine4& m, std::function<Affine4(int64_t)> animate, double fps)
      : base_(prepare(m)), animate_(std::move(animate)), fps_(fps), half_(std::abs(m.A(3, 3)) * 0.5 / fps) {}

  // Calls emit(sample, frame) for each frame the mapped sample lands on, in frame order.
  template <class Emit>
  Status map(const Hypersurfel& s, Emit&& emit) const {
    const Eigen::Vector4d p(s.position[0], s.position[1], s.position[2], s.t);
    const Eigen::Vector4d q = base_.m.A * p + base_.m.b;  // p' = A p + b
    // The frames whose time lies in the image of [t - dt/2, t + dt/2).
    const double lo = std::ceil((q[3] - half_) * fps_ - 1e-6), hi = std::ceil((q[3] + half_) * fps_ - 1e-6) - 1;
    if (hi < lo) return Status::ok();  // lands between frames: dropped
    if (!(lo >= 0 && hi < static_cast<double>(kIdMaxFrames))) {
      return Status::invalid_argument("the map sends a sample to time " + std::to_string(q[3]) +
                                      " s, outside the store's frame range 0.." + std::to_string(kIdMaxFrames - 1));
    }
    for (int64_t g = static_cast<int64_t>(lo); g <= static_cast<int64_t>(hi); ++g) {
      Hypersurfel o = s;
      Eigen::Vector3d x = q.head<3>();
      Eigen::Matrix3d S = base_.S;
      bool mirror = base_.mirror;
      if (animate_) {
        const Prepared& a = animated(g);
        x = a.S * x + a.m.b.head<3>();
        S = a.S * S;
        mirror = mirror != a.mirror;
      }
      for (int k = 0; k < 3; ++k) o.position[k] = static_cast<float>(x[k]);
      const Eigen::Vector3d t1 = S * Eigen::Vector3d(s.t1[0], s.t1[1], s.t1[2]);  // V' = A V A^T
      const Eigen::Vector3d t2 = S * Eigen::Vector3d(s.t2[0], s.t2[1], s.t2[2]);
      for (int k = 0; k < 3; ++k) {
        o.t1[k] = static_cast<float>(t1[k]);
        o.t2[k] = static_cast<float>(t2[k]);
      }
      if (mirror) o.flags ^= kFlagNormalFlip;  // t1' x t2' turns over under a mirror
      derive_normal(&o);
      o.t = static_cast<float>(g / fps_);  // as ingest writes frame times
      HV_RETURN_IF_ERROR(emit(o, g));
    }
    return Status::ok();
  }

 private:
  struct Prepared {
    Affine4 m;
    Eigen::Matrix3d S;
    bool mirror = false;
  };
  static Prepared prepare(const Affine4& m) {
    Prepared p{m, m.A.topLeftCorner<3, 3>(), false};
    p.mirror = p.S.determinant() < 0;
    return p;
  }
  const Prepared& animated(int64_t frame) const {
    auto it = animated_.find(frame);
    if (it == animated_.end()) it = animated_.emplace(frame, prepare(animate_(frame))).first;
    return it->second;
  }

  Prepared base_;
  std::function<Affine4(int64_t)> animate_;
  double fps_;
  double half_ = 0;
  mutable std::map<int64_t, Prepared> animated_;  // the pass is sequential
};

// Writes a tile's samples as one block per frame, in the order given (stable by time).
Status write_blocks(Store* store, const TileKey& key, std::vector<Hypersurfel>* v, EditStats* st) {
  std::stable_sort(v->begin(), v->end(), [](const Hypersurfel& a, const Hypersurfel& b) { return a.t < b.t; });
  const StoreOptions& so = store->options();
  for (size_t a = 0; a < v->size();) {
    size_t b = a;
    while (b < v->size() && (*v)[b].t == (*v)[a].t) ++b;
    EncodedBlock blk = encode_tile_block(so.grid, so.codec, so.zstd_level, key, v->data() + a, b - a);
    st->bytes_written += blk.bytes.size();
    HV_RETURN_IF_ERROR(store->append_block(blk));
    a = b;
  }
  return Status::ok();
}

// The edit's transaction, with what it changes besides blocks: selection counts, new
// frames, and the buffer of mapped samples by destination tile.
class EditTxn {
 public:
  EditTxn(Store* store, const EditOptions& o, EditStats* st) : store_(store), opt_(o), st_(st) {}
  ~EditTxn() {
    if (open_) store_->abort_txn();
  }

  Status begin(const std::string& what) {
    // An edit killed half-way left its transaction pending: it is forgotten (rerun whole).
    if (store_->pending_txn() && store_->pending_txn()->kind == "edit") HV_RETURN_IF_ERROR(store_->abort_txn());
    HV_RETURN_IF_ERROR(store_->begin_txn("edit", what));
    open_ = true;
    table_ = opt_.replace_all ? std::map<std::string, SelectionInfo>{} : store_->selections();
    if (opt_.replace_all) {
      for (const TileKey& k : store_->tile_keys()) HV_RETURN_IF_ERROR(store_->replace_tile(k));
    }
    if (!opt_.select_as.empty()) {
      HV_RETURN_IF_ERROR(add_selection_name(&table_, opt_.select_as));
      select_as_bit_ = 1u << table_[opt_.select_as].bit;
    }
    frames_ = store_->frames();
    return Status::ok();
  }

  uint32_t select_as_bit() const { return select_as_bit_; }

  // The object a mapped sample of object `old` (whose to-capture map is `old_to_capture`)
  // becomes: one new object per old one and edit, whose to-capture map undoes `map`'s
  // spatial part first (Sect. 6: a rotated object keeps its original orientation for
  // view-dependent texturing). All zeros stays all zeros (unknown cameras).
  // `source` holds the old object's entry; !same_rig: its cameras are not this store's.
  Status object_for(uint32_t old, const Store& source, bool same_rig, const Affine4& map, uint32_t* out) {
    auto it = objects_.find(old);
    if (it != objects_.end()) {
      *out = it->second;
      return Status::ok();
    }
    const auto& table = source.objects();
    const Eigen::Matrix4d old_to_capture =
        !same_rig ? Eigen::Matrix4d::Zero() : old < table.size() ? table[old] : Eigen::Matrix4d::Identity();
    Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();  // the spatial map, inverted
    const Eigen::Matrix3d S = map.A.topLeftCorner<3, 3>();
    inv.topLeftCorner<3, 3>() = S.inverse();
    inv.topRightCorner<3, 1>() = -S.inverse() * map.b.head<3>();
    const Eigen::Matrix4d m = old_to_capture(3, 3) == 0 ? Eigen::Matrix4d::Zero() : Eigen::Matrix4d(old_to_capture * inv);
    HV_RETURN_IF_ERROR(store_->add_object(m, out));
    objects_[old] = *out;
    return Status::ok();
  }

  void count(uint32_t bits, int64_t sign) {
    for (int b = 0; b < 32; ++b) {
      if (bits >> b & 1u) delta_[b] += sign;
    }
  }

  // A mapped sample for frame g: buffered, and written when the buffer is full.
  Status add(const Hypersurfel& h, int64_t frame) {
    if (!frames_.count(static_cast<int32_t>(frame))) {
      frames_.insert(static_cast<int32_t>(frame));
      new_frames_.push_back(static_cast<int32_t>(frame));
    }
    count(h.selection, +1);
    ++st_->written;
    buffer_[store_->options().grid.key_of(h.position, h.t)].push_back(h);
    buffered_ += sizeof(Hypersurfel);
    return buffered_ >= opt_.buffer_bytes ? flush() : Status::ok();
  }

  Status flush() {
    for (auto& [key, v] : buffer_) HV_RETURN_IF_ERROR(write_blocks(store_, key, &v, st_));
    buffer_.clear();
    buffered_ = 0;
    return Status::ok();
  }

  Status commit() {
    HV_RETURN_IF_ERROR(flush());
    for (auto& [name, info] : table_) {
      info.count = static_cast<uint64_t>(static_cast<int64_t>(info.count) + delta_[info.bit]);
    }
    HV_RETURN_IF_ERROR(store_->set_selections(table_));
    std::sort(new_frames_.begin(), new_frames_.end());
    HV_RETURN_IF_ERROR(store_->checkpoint(new_frames_, ""));
    HV_RETURN_IF_ERROR(store_->commit_txn());
    open_ = false;
    st_->frames_added = static_cast<int>(new_frames_.size());
    return Status::ok();
  }

 private:
  Store* store_;
  const EditOptions& opt_;
  EditStats* st_;
  bool open_ = false;
  std::map<std::string, SelectionInfo> table_;
  uint32_t select_as_bit_ = 0;
  int64_t delta_[32] = {};
  std::set<int32_t> frames_;
  std::vector<int32_t> new_frames_;
  std::map<TileKey, std::vector<Hypersurfel>> buffer_;
  size_t buffered_ = 0;
  std::map<uint32_t, uint32_t> objects_;  // old object -> the one this edit made of it
};


Eigen::Matrix4d units_scale(double s) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = m(1, 1) = m(2, 2) = s;
  return m;
}

}  // namespace

Affine4 Affine4::after(const Affine4& first) const { return Affine4{A * first.A, A * first.b + b}; }

Affine4 Affine4::inverse() const {
  const Eigen::Matrix4d inv = A.inverse();
  return Affine4{inv, -inv * b};
}

bool Affine4::invertible() const { return std::abs(A.determinant()) > 1e-12; }

Status edit_selection(Store* store, const std::string& selection, EditAction action, const EditOptions& o,
                      EditStats* stats) {
  EditStats st;
  uint32_t mask = 0;
  HV_RETURN_IF_ERROR(selection_mask(*store, selection, &mask));
  const char* names[] = {"delete", "transform", "clone"};
  EditTxn txn(store, o, &st);
  HV_RETURN_IF_ERROR(txn.begin(std::string("{\"action\":\"") + names[static_cast<int>(action)] +
                               "\",\"selection\":\"" + selection + "\"}"));
  const SampleMapper mapper(o.map, o.animate, store->options().grid.fps);
  const std::vector<TileKey> keys = store->tile_keys();  // the version the edit started from
  for (const TileKey& k : keys) {
    if (!(store->tile_meta(k)->selection_bits & mask)) continue;  // holds none of the selection
    TileCache::Handle h;
    HV_RETURN_IF_ERROR(store->read_tile(k, &h));
    ++st.tiles_read;
    const std::vector<Hypersurfel>& in = h.tile().surfels;
    std::vector<Hypersurfel> kept;
    size_t hits = 0;
    for (const Hypersurfel& s : in) hits += (s.selection & mask) != 0;
    if (hits == 0) continue;
    st.selected += hits;
    if (action != EditAction::kClone) kept.reserve(in.size() - hits);
    for (const Hypersurfel& s : in) {
      if (!(s.selection & mask)) {
        if (action != EditAction::kClone) kept.push_back(s);
        continue;
      }
      if (action == EditAction::kDelete) {
        txn.count(s.selection, -1);
        continue;
      }
      bool first = true;
      Hypersurfel src = s;
      HV_RETURN_IF_ERROR(txn.object_for(s.object, *store, true, o.map, &src.object));
      Status ms = mapper.map(src, [&](Hypersurfel m, int64_t frame) -> Status {
        if (action == EditAction::kClone || !first) {  // a copy: a new id, the clone's selection only
          HV_RETURN_IF_ERROR(store->allocate_ids(1, &m.id));
          if (action == EditAction::kClone) m.selection = txn.select_as_bit();
        }
        first = false;
        return txn.add(m, frame);
      });
      HV_RETURN_IF_ERROR(ms);
      if (action == EditAction::kTransform) {
        if (first) ++st.dropped;
        txn.count(s.selection, -1);  // the moved sample leaves; its copies were counted in
      }
    }
    if (action != EditAction::kClone) {
      st.removed += hits;
      HV_RETURN_IF_ERROR(store->replace_tile(k));
      HV_RETURN_IF_ERROR(write_blocks(store, k, &kept, &st));
      ++st.tiles_rewritten;
    }
  }
  HV_RETURN_IF_ERROR(txn.commit());
  if (stats) *stats = st;
  return Status::ok();
}

Status selection_centroids(const Store& store, const std::string& selection, std::map<int64_t, Eigen::Vector3d>* out) {
  uint32_t mask = 0;
  HV_RETURN_IF_ERROR(selection_mask(store, selection, &mask));
  std::map<int64_t, std::pair<Eigen::Vector3d, uint64_t>> sums;
  const Grid& g = store.options().grid;
  for (const TileKey& k : store.tile_keys()) {
    TileCache::Handle h;
    HV_RETURN_IF_ERROR(store.read_tile(k, &h));
    for (const Hypersurfel& s : h.tile().surfels) {
      if (!(s.selection & mask)) continue;
      auto& [sum, n] = sums[g.frame_of_time(s.t)];
      if (n == 0) sum.setZero();
      sum += Eigen::Vector3d(s.position[0], s.position[1], s.position[2]);
      ++n;
    }
  }
  out->clear();
  for (const auto& [f, sn] : sums) (*out)[f] = sn.first / static_cast<double>(sn.second);
  return Status::ok();
}

Status paste_samples(const Store& source, const std::string& selection, Store* dest, const EditOptions& o,
                     EditStats* stats) {
  EditStats st;
  uint32_t mask = 0;
  if (!selection.empty()) HV_RETURN_IF_ERROR(selection_mask(source, selection, &mask));
  EditTxn txn(dest, o, &st);
  HV_RETURN_IF_ERROR(txn.begin("{\"action\":\"paste\",\"from\":\"" + source.path() + "\",\"selection\":\"" +
                               selection + "\"}"));
  // Source scene units to the destination's, then the map.
  const double units = dest->options().units_per_metre / source.options().units_per_metre;
  const Affine4 map = o.map.after(Affine4{units_scale(units), Eigen::Vector4d::Zero()});
  const SampleMapper mapper(map, o.animate, dest->options().grid.fps);
  // Capture camera indices mean the same cameras only when both stores hold the same rig.
  const bool same_rig = cameras_to_json(source.rig()) == cameras_to_json(dest->rig());
  const std::vector<TileKey> keys = source.tile_keys();
  for (const TileKey& k : keys) {
    if (mask && !(source.tile_meta(k)->selection_bits & mask)) continue;
    TileCache::Handle h;
    HV_RETURN_IF_ERROR(source.read_tile(k, &h));
    ++st.tiles_read;
    for (const Hypersurfel& s : h.tile().surfels) {
      if (mask && !(s.selection & mask)) continue;
      ++st.selected;
      Hypersurfel src = s;
      src.selection = 0;
      HV_RETURN_IF_ERROR(txn.object_for(s.object, source, same_rig, map, &src.object));
      bool landed = false;
      HV_RETURN_IF_ERROR(mapper.map(src, [&](Hypersurfel m, int64_t frame) -> Status {
        landed = true;
        HV_RETURN_IF_ERROR(dest->allocate_ids(1, &m.id));
        m.selection = txn.select_as_bit();
        return txn.add(m, frame);
      }));
      if (!landed) ++st.dropped;
    }
  }
  HV_RETURN_IF_ERROR(txn.commit());
  if (stats) *stats = st;
  return Status::ok();
}

}  // namespace hv
