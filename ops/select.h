#pragma once
// Selection (paper Sect. 4.1): named selections stored with the hypervolume as one bit of
// Hypersurfel::selection each, changed by region tools and combined with modes.
//
// Tools are predicates over samples: a screen region (marquee rectangle or lasso polygon)
// of a camera extruded through the slice, hidden surfaces included; or spheres (the 3D
// paintbrush, with centres already resolved to 3D; jobs/ resolves screen strokes through a
// rendered z-buffer). apply_selection() rewrites, inside one store transaction, every tile
// whose bits change: a failed or killed run leaves the selection as it was.
// Thread-safety: apply_selection() needs the store's single writer.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "store/model/camera.h"
#include "store/store.h"

namespace hv {

enum class SelectMode { kReplace, kAdd, kDifference, kIntersection };
// The modes by name, in the order the help lists them: replace, add, difference, intersection.
const std::vector<std::pair<std::string, SelectMode>>& select_mode_names();
bool parse_select_mode(const std::string& name, SelectMode* out);

// Which samples a tool marks (before the mode combines them with the old selection).
// Its const methods may be called from several threads at once (the graph cut asks them
// of a frame's samples in parallel).
class Region {
 public:
  virtual ~Region() = default;
  virtual bool contains(const Hypersurfel& s) const = 0;
  virtual bool may_touch(const Bounds4& b) const = 0;  // conservative tile culling
  // Sets hit[i] for the samples of one tile inside the region (hit is zeroed, sized
  // like tile). The default asks contains() of every sample.
  virtual void mark(const std::vector<Hypersurfel>& tile, double fps,
                    std::vector<uint8_t>* hit) const;
  // A region painted as several strokes: how many, and the first stroke holding a sample
  // (-1: none), so a tool can count each stroke's samples. One stroke by default.
  virtual int strokes() const { return 1; }
  virtual int stroke_of(const Hypersurfel& s) const { return contains(s) ? 0 : -1; }
};

// The samples every one of `parts` holds (a region of interest as marquees drawn in
// several views).
class AllOfRegion : public Region {
 public:
  explicit AllOfRegion(std::vector<std::unique_ptr<Region>> parts) : parts_(std::move(parts)) {}
  bool contains(const Hypersurfel& s) const override {
    for (const auto& p : parts_) {
      if (!p->contains(s)) return false;
    }
    return true;
  }
  bool may_touch(const Bounds4& b) const override {
    for (const auto& p : parts_) {
      if (!p->may_touch(b)) return false;
    }
    return true;
  }

 private:
  std::vector<std::unique_ptr<Region>> parts_;
};

// A marquee (4 corners) or lasso (any simple polygon) in the image of `camera`, in pixel
// coordinates (column, row from the top), for samples with frame in [first, last].
// A matte painted in a capture camera, one per frame (a roto mask): a sample is inside
// where its pixel in that camera is inside the matte of the sample's frame, extruded
// through the camera as the marquee is (hidden surfaces too); frames without a matte
// hold nothing.
class MaskRegion : public Region {
 public:
  // masks[f - first_frame]: camera.width x camera.height bits, row 0 on top, pixel i bit
  // i % 64 of word i / 64, set inside (one bit a pixel a frame in memory).
  MaskRegion(Camera camera, int first_frame, std::vector<std::vector<uint64_t>> masks, double fps);
  bool contains(const Hypersurfel& s) const override;
  bool may_touch(const Bounds4& b) const override;

 private:
  Camera camera_;
  int first_;
  std::vector<std::vector<uint64_t>> masks_;
  double fps_;
};

class ScreenRegion : public Region {
 public:
  ScreenRegion(Camera camera, std::vector<Eigen::Vector2d> polygon, int first_frame, int last_frame,
               double fps);
  static ScreenRegion marquee(const Camera& camera, double x0, double y0, double x1, double y1,
                              int first, int last, double fps);
  bool contains(const Hypersurfel& s) const override;
  bool may_touch(const Bounds4& b) const override;

 private:
  Camera camera_;
  std::vector<Eigen::Vector2d> polygon_;
  double t0_, t1_;
};

// An axis-aligned box of space over a frame range (a region of interest).
class BoxRegion : public Region {
 public:
  BoxRegion(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int first_frame, int last_frame,
            double fps)
      : lo_(lo), hi_(hi), t0_((first_frame - 0.5) / fps), t1_((last_frame + 0.5) / fps) {}
  bool contains(const Hypersurfel& s) const override {
    if (s.t < t0_ || s.t > t1_) return false;
    for (int i = 0; i < 3; ++i) {
      if (s.position[i] < lo_[i] || s.position[i] > hi_[i]) return false;
    }
    return true;
  }
  bool may_touch(const Bounds4& b) const override {
    for (int i = 0; i < 3; ++i) {
      if (b.hi[i] < lo_[i] || b.lo[i] > hi_[i]) return false;
    }
    return !(b.hi[3] < t0_ || b.lo[3] > t1_);
  }

 private:
  Eigen::Vector3d lo_, hi_;
  double t0_, t1_;
};

// 3D paintbrush: spheres of a radius around centres at given frames.
struct BrushDab {
  Eigen::Vector3d centre;
  int frame = 0;
  int stroke = 0;  // the stroke it belongs to (0, 1, ...: strokes are numbered from 0 without gaps)
};
class SphereRegion : public Region {
 public:
  SphereRegion(std::vector<BrushDab> dabs, double radius, double fps);
  bool contains(const Hypersurfel& s) const override;
  bool may_touch(const Bounds4& b) const override;
  int strokes() const override { return strokes_; }
  int stroke_of(const Hypersurfel& s) const override;
  // kd-tree (nanoflann) radius queries around every dab centre.
  void mark(const std::vector<Hypersurfel>& tile, double fps,
            std::vector<uint8_t>* hit) const override;
  const std::vector<BrushDab>& dabs() const { return dabs_; }
  double radius() const { return radius_; }

 private:
  // The dabs of a frame by cell of a grid of side 2 radius, so a sample tests only the dabs
  // of its own cell: a cell's dabs (input order) are cell_dabs_[first, first + count).
  struct Cell {
    int64_t frame, x, y, z;
    uint32_t first, count;
    auto key() const { return std::tie(frame, x, y, z); }
  };
  bool cell_of(int frame, const double* p, Cell* key) const;

  std::vector<BrushDab> dabs_;
  std::vector<uint32_t> by_frame_;  // dab indices by frame, in input order within a frame
  std::vector<Cell> cells_;         // sorted by (frame, x, y, z); empty when radius <= 0
  std::vector<uint32_t> cell_dabs_;
  double radius_, fps_;
  int strokes_ = 0;
};

struct SelectStats {
  uint64_t tiles_visited = 0;
  uint64_t tiles_rewritten = 0;
  uint64_t samples_in_region = 0;
  uint64_t selected = 0;  // samples with the bit set afterwards
};

// Hears how far a selection is: `done` of the `total` tiles it rewrites.
using TileProgress = std::function<void(uint64_t done, uint64_t total)>;

// Sets or combines the named selection (created with the next free bit if new; at most
// 32). Kd-tree range queries (nanoflann) find the samples of each brush dab in a tile.
Status apply_selection(Store* store, const std::string& name, const Region& region, SelectMode mode,
                       SelectStats* stats, const TileProgress& progress = nullptr);

// The same change written in parts, for regions known a piece at a time (a windowed graph
// cut): apply() each region to the tiles it alone may touch, then commit(). All parts go
// into one store transaction: the change is all or nothing. Destroying an edit that was
// not committed aborts it. A "select" transaction left pending by a killed run is aborted
// by begin(); any other pending transaction is reported (Busy).
class SelectionEdit {
 public:
  static Status begin(Store* store, const std::string& name, SelectMode mode,
                      std::unique_ptr<SelectionEdit>* out);
  ~SelectionEdit();
  SelectionEdit(const SelectionEdit&) = delete;
  SelectionEdit& operator=(const SelectionEdit&) = delete;

  // Applies `region` to the tiles of time cells [t_lo, t_hi] (TileKey::t), each tile at
  // most once per edit (a tile already applied is skipped).
  Status apply(const Region& region, int32_t t_lo, int32_t t_hi,
               const TileProgress& progress = nullptr);
  // The tiles never applied see an empty region (which matters for replace and
  // intersection); then the selection table is set and the transaction commits.
  Status commit(SelectStats* stats);

 private:
  SelectionEdit(Store* store, std::map<std::string, SelectionInfo> table, std::string name,
                SelectMode mode);
  Status apply_tile(const TileKey& key, const Region* region);

  Store* store_;
  std::map<std::string, SelectionInfo> table_;
  std::string name_;
  SelectMode mode_;
  uint32_t mask_;
  std::set<TileKey> done_;
  int64_t delta_ = 0;
  SelectStats stats_;
  Store::Txn txn_;  // aborted if never committed
};

// A selection name: 1 to 255 bytes of UTF-8 without control characters (quotes,
// backslashes and non-ASCII are fine: names are stored through the JSON library and read
// back exactly). InvalidArgument saying why, with the name shown escaped and shortened.
Status check_selection_name(const std::string& name);

// Adds `name` to a selection table with the lowest free bit, unless it is there already.
// InvalidArgument when all 32 bits are in use or the name is not one (check_selection_name).
Status add_selection_name(std::map<std::string, SelectionInfo>* table, const std::string& name);

// Renames selection `from` to `to` (its bit and samples unchanged) as one store
// transaction. InvalidArgument when `from` is absent, `to` is taken or not a name.
Status rename_selection(Store* store, const std::string& from, const std::string& to);

// The bit mask of a named selection; InvalidArgument naming the known ones if absent.
Status selection_mask(const Store& store, const std::string& name, uint32_t* mask);

}  // namespace hv
