// Editing (ops/edit.h).
#include "ops/edit.h"

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <Eigen/LU>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <vector>

#include "ops/select.h"
#include "store/base/json_text.h"
#include "store/base/ordered_pipeline.h"

namespace hv {
namespace {

// Maps samples by a 4D affine map onto the store's frames, then by the animation of the
// frame each lands on.
class SampleMapper {
 public:
  SampleMapper(const Affine4& m, std::function<Affine4(int64_t)> animate, double fps)
      : base_(prepare(m)),
        animate_(std::move(animate)),
        fps_(fps),
        half_(std::abs(m.A(3, 3)) * 0.5 / fps) {}

  // Calls emit(sample, frame) for each frame the mapped sample lands on, in frame order.
  template <class Emit>
  Status map(const Hypersurfel& s, Emit&& emit) const {
    const Eigen::Vector4d p(s.position[0], s.position[1], s.position[2], s.t);
    const Eigen::Vector4d q = base_.m.A * p + base_.m.b;  // p' = A p + b
    // The frames whose time lies in the image of [t - dt/2, t + dt/2).
    double lo = std::ceil((q[3] - half_) * fps_ - 1e-6),
           hi = std::ceil((q[3] + half_) * fps_ - 1e-6) - 1;
    if (hi < lo) return Status::ok();  // lands between frames: dropped
    // A spread that reaches past either end of the frames a store can hold keeps the
    // frames inside (slow motion about frame 0 spreads frame 0 over frames -1 and 0);
    // a sample wholly outside them is an error.
    if (!(hi >= 0 && lo < static_cast<double>(kIdMaxFrames))) {
      return Status::invalid_argument("the map sends a sample to time " + std::to_string(q[3]) +
                                      " s, outside the store's frame range 0.." +
                                      std::to_string(kIdMaxFrames - 1));
    }
    lo = std::max(lo, 0.0);
    hi = std::min(hi, static_cast<double>(kIdMaxFrames - 1));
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
    std::lock_guard<std::mutex> l(mu_);  // map nodes stay put: the reference outlives the lock
    auto it = animated_.find(frame);
    if (it == animated_.end()) it = animated_.emplace(frame, prepare(animate_(frame))).first;
    return it->second;
  }

  Prepared base_;
  std::function<Affine4(int64_t)> animate_;
  double fps_;
  double half_ = 0;
  mutable std::mutex mu_;
  mutable std::map<int64_t, Prepared> animated_;  // tiles are mapped on several threads
};

// A tile's samples as one encoded block per frame, in the order given (stable by time).
std::vector<EncodedBlock> encode_blocks(const Store& store, const TileKey& key,
                                        std::vector<Hypersurfel>* v) {
  const StoreOptions& so = store.options();
  std::stable_sort(v->begin(), v->end(),
                   [](const Hypersurfel& a, const Hypersurfel& b) { return a.t < b.t; });
  std::vector<EncodedBlock> out;
  for (size_t a = 0; a < v->size();) {
    size_t b = a;
    while (b < v->size() && (*v)[b].t == (*v)[a].t) ++b;
    out.push_back(encode_tile_block(so.grid, so.codec, so.zstd_level, key, v->data() + a, b - a,
                                    store.rig()));
    a = b;
  }
  return out;
}

Status append_blocks(Store* store, const std::vector<EncodedBlock>& blocks, EditStats* st) {
  for (const EncodedBlock& blk : blocks) {
    st->bytes_written += blk.bytes.size();
    HV_RETURN_IF_ERROR(store->append_block(blk));
  }
  return Status::ok();
}

// The edit's transaction, with what it changes besides blocks: selection counts, new
// frames, and the buffer of mapped samples by destination tile.
class EditTxn {
 public:
  EditTxn(Store* store, const EditOptions& o, EditStats* st) : store_(store), opt_(o), st_(st) {}

  Status begin(const std::string& what) {
    // An edit killed half-way left its transaction pending: it is forgotten (rerun whole).
    if (store_->pending_txn() && store_->pending_txn()->kind == "edit")
      HV_RETURN_IF_ERROR(store_->abort_txn());
    HV_RETURN_IF_ERROR(store_->begin("edit", what, &txn_));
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

  // The object a mapped sample of object `old` becomes where `map` (then options.animate,
  // when set) sends it to `frame` (object_for below).
  Status object_at(uint32_t old, const Store& source, bool same_rig, const Affine4& map,
                   int64_t frame, uint32_t* out) {
    if (!opt_.animate) return object_for(old, source, same_rig, map, -1, out);
    return object_for(old, source, same_rig, opt_.animate(frame).after(map), frame, out);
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
    // Encoded in parallel, appended in key order (the same store at any thread count).
    std::vector<std::pair<const TileKey, std::vector<Hypersurfel>>*> tiles;
    for (auto& kv : buffer_) tiles.push_back(&kv);
    std::vector<std::vector<EncodedBlock>> encoded(tiles.size());
    tbb::parallel_for(size_t{0}, tiles.size(), [&](size_t i) {
      encoded[i] = encode_blocks(*store_, tiles[i]->first, &tiles[i]->second);
    });
    for (const auto& blocks : encoded) HV_RETURN_IF_ERROR(append_blocks(store_, blocks, st_));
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
    HV_RETURN_IF_ERROR(txn_.commit());
    st_->frames_added = static_cast<int>(new_frames_.size());
    return Status::ok();
  }

 private:
  // The object a mapped sample of object `old` (whose to-capture map is `old_to_capture`)
  // becomes: one new object per old one and edit (and per frame, `frame` >= 0, when the
  // edit is animated), whose to-capture map undoes `map`'s spatial part first (Sect. 6: a
  // rotated object keeps its original orientation for view-dependent texturing). All
  // zeros stays all zeros (unknown cameras). `source` holds the old object's entry;
  // !same_rig: its cameras are not this store's.
  Status object_for(uint32_t old, const Store& source, bool same_rig, const Affine4& map,
                    int64_t frame, uint32_t* out) {
    const std::pair<uint32_t, int64_t> key(old, frame);
    auto it = objects_.find(key);
    if (it != objects_.end()) {
      *out = it->second;
      return Status::ok();
    }
    HV_RETURN_IF_ERROR(
        store_->add_object(moved_object_to_capture(source, old, same_rig, map), out));
    objects_[key] = *out;
    return Status::ok();
  }

  Store* store_;
  const EditOptions& opt_;
  EditStats* st_;
  Store::Txn txn_;  // aborted if the edit fails
  std::map<std::string, SelectionInfo> table_;
  uint32_t select_as_bit_ = 0;
  int64_t delta_[32] = {};
  std::set<int32_t> frames_;
  std::vector<int32_t> new_frames_;
  std::map<TileKey, std::vector<Hypersurfel>> buffer_;
  size_t buffered_ = 0;
  std::map<std::pair<uint32_t, int64_t>, uint32_t>
      objects_;  // (old object, frame or -1) -> the one made of it
};

// A sample copied in (paste, media): mapped; each copy gets a new id and the select_as
// selection.
// `set_object`, when given, picks each copy's object by the frame it lands on.
Status add_copy(
    EditTxn& txn, Store* dest, const SampleMapper& mapper, const Hypersurfel& src, EditStats* st,
    const std::function<Status(int64_t frame, uint32_t* object)>& set_object = nullptr) {
  bool landed = false;
  HV_RETURN_IF_ERROR(mapper.map(src, [&](Hypersurfel m, int64_t frame) -> Status {
    landed = true;
    if (set_object) HV_RETURN_IF_ERROR(set_object(frame, &m.object));
    HV_RETURN_IF_ERROR(dest->allocate_ids(1, &m.id));
    m.selection = txn.select_as_bit();
    return txn.add(m, frame);
  }));
  if (!landed) ++st->dropped;
  return Status::ok();
}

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

Status edit_selection(Store* store, const std::string& selection, EditAction action,
                      const EditOptions& o, EditStats* stats) {
  EditStats st;
  uint32_t mask = 0;
  HV_RETURN_IF_ERROR(selection_mask(*store, selection, &mask));
  // replace_all empties the store first: only a paste into a clipboard means that.
  if (o.replace_all)
    return Status::invalid_argument("edit_selection: replace_all is a paste option");
  const char* names[] = {"delete", "transform", "clone"};
  EditTxn txn(store, o, &st);
  HV_RETURN_IF_ERROR(txn.begin(
      json_text({{"action", names[static_cast<int>(action)]}, {"selection", selection}})));
  const SampleMapper mapper(o.map, o.animate, store->options().grid.fps);
  const std::shared_ptr<const Version> from =
      store->current();  // the version the edit started from
  std::vector<TileKey> keys;
  for (const TileKey& k : from->tiles.keys()) {
    if (from->tile(k)->selection_bits & mask)
      keys.push_back(k);  // the others hold none of the selection
  }
  // Tiles are read, split, mapped and re-encoded in parallel; what needs the order (ids,
  // objects, counts, the store's appends) runs serially in tile order, so the store is
  // the same at any thread count.
  struct Mapped {
    Hypersurfel h;
    int64_t frame = 0;
    bool copy = false;  // a second frame of a slowed-down sample (transform), or any clone
  };
  struct TileWork {
    TileKey key;
    Status status;
    size_t hits = 0;
    std::vector<uint32_t> gone;  // selection bits of each sample that leaves its tile
    std::vector<Mapped> mapped;
    std::vector<EncodedBlock> kept;
    uint64_t dropped = 0;
  };
  auto process = [&](TileWork* w) {
    TileCache::Handle h;
    w->status = store->read_tile(*from, w->key, &h);
    if (!w->status.is_ok()) return;
    const std::vector<Hypersurfel>& in = h.tile().surfels;
    for (const Hypersurfel& s : in) w->hits += (s.selection & mask) != 0;
    if (w->hits == 0) return;
    std::vector<Hypersurfel> kept;
    if (action != EditAction::kClone) kept.reserve(in.size() - w->hits);
    for (const Hypersurfel& s : in) {
      if (!(s.selection & mask)) {
        if (action != EditAction::kClone) kept.push_back(s);
        continue;
      }
      if (action != EditAction::kClone) w->gone.push_back(s.selection);
      if (action == EditAction::kDelete) continue;
      bool first = true;
      w->status = mapper.map(s, [&](const Hypersurfel& m, int64_t frame) -> Status {
        w->mapped.push_back(Mapped{m, frame, action == EditAction::kClone || !first});
        first = false;
        return Status::ok();
      });
      if (!w->status.is_ok()) return;
      if (first) ++w->dropped;
    }
    if (action != EditAction::kClone) w->kept = encode_blocks(*store, w->key, &kept);
  };
  auto apply = [&](TileWork* w) -> Status {
    HV_RETURN_IF_ERROR(w->status);
    ++st.tiles_read;
    if (w->hits == 0) return Status::ok();
    st.selected += w->hits;
    for (Mapped& m : w->mapped) {
      HV_RETURN_IF_ERROR(txn.object_at(m.h.object, *store, true, o.map, m.frame, &m.h.object));
      if (m.copy) {  // a copy: a new id, a clone's copies the clone's selection only
        HV_RETURN_IF_ERROR(store->allocate_ids(1, &m.h.id));
        if (action == EditAction::kClone) m.h.selection = txn.select_as_bit();
      }
      HV_RETURN_IF_ERROR(txn.add(m.h, m.frame));
    }
    for (uint32_t bits : w->gone) txn.count(bits, -1);  // the moved or deleted sample leaves
    if (action == EditAction::kTransform) st.dropped += w->dropped;
    if (action != EditAction::kClone) {
      st.removed += w->hits;
      HV_RETURN_IF_ERROR(store->replace_tile(w->key));
      HV_RETURN_IF_ERROR(append_blocks(store, w->kept, &st));
      ++st.tiles_rewritten;
    }
    return Status::ok();
  };
  uint64_t applied = 0;  // tiles the last stage has applied
  using Work = std::shared_ptr<TileWork>;
  OrderedPipeline<Work> pipe;
  pipe.tokens = 2 * static_cast<size_t>(std::max(1, tbb::this_task_arena::max_concurrency()));
  pipe.make = [&](size_t i) {
    auto w = std::make_shared<TileWork>();
    w->key = keys[i];
    return w;
  };
  pipe.work = [&](Work& w) {
    process(w.get());
    return Status::ok();  // its status is apply's to report, in order
  };
  pipe.label = [](const Work& w) { return "editing tile " + w->key.to_string(); };
  pipe.finish = [&](Work& w) {
    HV_RETURN_IF_ERROR(apply(w.get()));
    if (o.on_tiles) o.on_tiles(++applied, keys.size());
    return Status::ok();
  };
  HV_RETURN_IF_ERROR(run_ordered(keys.size(), pipe));
  HV_RETURN_IF_ERROR(txn.commit());
  if (stats) *stats = st;
  return Status::ok();
}

Status selection_centroids(const Store& store, const std::string& selection,
                           std::map<int64_t, Eigen::Vector3d>* out) {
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

Eigen::Matrix4d moved_object_to_capture(const Store& source, uint32_t old, bool same_rig,
                                        const Affine4& map) {
  const auto& table = source.objects();
  const Eigen::Matrix4d old_to_capture = !same_rig            ? Eigen::Matrix4d::Zero()
                                         : old < table.size() ? table[old]
                                                              : Eigen::Matrix4d::Identity();
  if (old_to_capture(3, 3) == 0) return Eigen::Matrix4d::Zero();
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();  // the spatial map, inverted
  const Eigen::Matrix3d S = map.A.topLeftCorner<3, 3>();
  inv.topLeftCorner<3, 3>() = S.inverse();
  inv.topRightCorner<3, 1>() = -S.inverse() * map.b.head<3>();
  return old_to_capture * inv;
}

Status paste_samples(const Store& source, const std::string& selection, Store* dest,
                     const EditOptions& o, EditStats* stats) {
  EditStats st;
  uint32_t mask = 0;
  if (!selection.empty()) HV_RETURN_IF_ERROR(selection_mask(source, selection, &mask));
  EditTxn txn(dest, o, &st);
  HV_RETURN_IF_ERROR(txn.begin(
      json_text({{"action", "paste"}, {"from", source.path()}, {"selection", selection}})));
  // Source scene units to the destination's, then the map.
  const double units = dest->options().units_per_metre / source.options().units_per_metre;
  const Affine4 map = o.map.after(Affine4{units_scale(units), Eigen::Vector4d::Zero()});
  const SampleMapper mapper(map, o.animate, dest->options().grid.fps);
  // Capture camera indices mean the same cameras only when both stores hold the same rig.
  const bool same_rig = cameras_to_json(source.rig()) == cameras_to_json(dest->rig());
  std::vector<TileKey> keys;  // the tiles that may hold the selection
  for (const TileKey& k : source.tile_keys()) {
    if (!mask || (source.tile_meta(k)->selection_bits & mask)) keys.push_back(k);
  }
  uint64_t done = 0;
  for (const TileKey& k : keys) {
    TileCache::Handle h;
    HV_RETURN_IF_ERROR(source.read_tile(k, &h));
    ++st.tiles_read;
    for (const Hypersurfel& s : h.tile().surfels) {
      if (mask && !(s.selection & mask)) continue;
      ++st.selected;
      Hypersurfel src = s;
      src.selection = 0;
      HV_RETURN_IF_ERROR(
          add_copy(txn, dest, mapper, src, &st, [&](int64_t frame, uint32_t* object) {
            return txn.object_at(s.object, source, same_rig, map, frame, object);
          }));
    }
    if (o.on_tiles) o.on_tiles(++done, keys.size());
  }
  HV_RETURN_IF_ERROR(txn.commit());
  if (stats) *stats = st;
  return Status::ok();
}

Status insert_samples(Store* dest, const std::string& what,
                      const std::function<Status(const SampleSink&)>& produce, const EditOptions& o,
                      uint32_t* object, EditStats* stats) {
  EditStats st;
  EditTxn txn(dest, o, &st);
  HV_RETURN_IF_ERROR(txn.begin(what));
  HV_RETURN_IF_ERROR(dest->add_object(Eigen::Matrix4d::Zero(), object));
  const SampleMapper mapper(o.map, o.animate, dest->options().grid.fps);
  HV_RETURN_IF_ERROR(produce([&](const Hypersurfel& s) -> Status {
    ++st.selected;
    Hypersurfel src = s;
    src.object = *object;
    src.selection = 0;
    return add_copy(txn, dest, mapper, src, &st);
  }));
  HV_RETURN_IF_ERROR(txn.commit());
  if (stats) *stats = st;
  return Status::ok();
}

struct EditMapper::Impl {
  SampleMapper mapper;
};

EditMapper::EditMapper(const Affine4& map, std::function<Affine4(int64_t frame)> animate,
                       double fps)
    : impl_(new Impl{SampleMapper(map, std::move(animate), fps)}) {}
EditMapper::~EditMapper() = default;

Status EditMapper::map(const Hypersurfel& sample,
                       const std::function<Status(const Hypersurfel&, int64_t frame)>& emit) const {
  return impl_->mapper.map(sample, [&](const Hypersurfel& o, int64_t g) { return emit(o, g); });
}

}  // namespace hv
