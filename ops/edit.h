#pragma once
// Editing (paper Sect. 5): delete, transform and clone a named selection, and paste the
// samples of another store (a clipboard, or a second capture: compositing of scenes).
// Each call is one store transaction: a failed or killed edit leaves the store exactly
// as it was (a killed edit's pending transaction is aborted by the next edit).
//
// A 4D affine map p' = A p + b acts on (x, y, z, t), t in seconds. Positions move by it;
// the tangents t1, t2 by its spatial block, so the Eq. 3 covariance becomes
// V' = A V A^T (the normal follows as normalise(t1' x t2'), kept on the same side of the
// surface under a mirror). The store samples time at its frames, so a moved sample lands
// on every frame whose time lies in the image of its own frame interval
// [t - dt/2, t + dt/2): one frame for time shifts, several when |A_tt| > 1 (slow motion:
// the first copy keeps the sample's id, the others take new ids), none for some samples
// when |A_tt| < 1 (fast motion drops frames). Samples are re-binned into the tiles they
// land in; frames outside the store's range extend it.
//
// Each edit gives the samples it maps a new object id (Hypersurfel::object) per object
// they belonged to, whose entry in the store's object table maps them back to where they
// were captured (the spatial part of the map, undone; an animated edit makes one object
// per frame, undoing that frame's map), so view-dependent texturing weights capture
// cameras by an object's original orientation (Sect. 6).
// Pasted samples keep that only when both stores hold the same capture rig.
//
// Out of core: one pass over the tiles in key order; the moved samples are buffered by
// destination tile and appended as blocks whenever the buffer reaches buffer_bytes. The
// result does not depend on the thread count: tiles are read, split, mapped and
// re-encoded in parallel, and ids, objects, counts and appends follow in tile order.
// Thread-safety: needs the store's single writer.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "ops/select.h"  // TileProgress
#include "store/store.h"

namespace hv {

struct Affine4 {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  // This map after `first`: p -> A (first.A p + first.b) + b.
  Affine4 after(const Affine4& first) const;
  Affine4 inverse() const;
  bool invertible() const;
};

enum class EditAction {
  kDelete,     // remove the selection's samples
  kTransform,  // move them by the map (ids kept)
  kClone,      // add mapped copies with new ids; the originals stay
};

struct EditOptions {
  Affine4 map;  // kTransform, kClone
  // Animated maps (content trajectory scripting, Sect. 7): when set, a sample that `map`
  // sends to frame g is then moved by animate(g) (keyframes, a followed trajectory).
  std::function<Affine4(int64_t frame)> animate;
  std::string select_as;  // kClone / paste: the copies form (or join) this named selection
  size_t buffer_bytes = 64u << 20;  // moved samples held before they are written
  bool replace_all =
      false;  // paste: the destination's samples and selections go first (a clipboard)
  // Hears how far the edit is: `done` of the `total` tiles it reads (edit_selection: those
  // holding the selection; paste_samples: the source's), called serially, as each is done.
  TileProgress on_tiles;
};

struct EditStats {
  uint64_t tiles_read = 0;
  uint64_t tiles_rewritten = 0;  // source tiles written again without the selection
  uint64_t selected = 0;         // samples of the selection (or pasted)
  uint64_t removed = 0;          // samples taken out of their tile
  uint64_t written = 0;          // mapped samples written (moved or copies)
  uint64_t dropped = 0;          // mapped samples that landed on no frame (|A_tt| < 1)
  uint64_t bytes_written = 0;    // encoded block bytes
  int frames_added = 0;          // frames the store did not have before
};

// Where an edit sends samples: edit_selection's own map and animation, which a front end's
// preview uses to show what the edit will write. Thread-safe.
// The object_to_capture matrix (render/splat.h) an edit gives the object a sample of
// object `old` of `source` joins when `map` (its spatial part) moves it: where its capture
// camera saw it, or all zeros when none of the edited store's cameras did (`same_rig`
// false: another rig; or the sample was already so).
Eigen::Matrix4d moved_object_to_capture(const Store& source, uint32_t old, bool same_rig,
                                        const Affine4& map);

class EditMapper {
 public:
  EditMapper(const Affine4& map, std::function<Affine4(int64_t frame)> animate, double fps);
  ~EditMapper();
  // For each store frame the mapped sample lands on, in frame order, emit(mapped, frame):
  // the sample as the edit writes it (position, tangents and normal mapped, V' = A V A^T;
  // its time the frame's). InvalidArgument when the map sends it outside the frames a
  // store can hold.
  Status map(const Hypersurfel& sample,
             const std::function<Status(const Hypersurfel&, int64_t frame)>& emit) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Applies `action` to the samples of the named selection. InvalidArgument if the
// selection does not exist.
Status edit_selection(Store* store, const std::string& selection, EditAction action,
                      const EditOptions& options, EditStats* stats);

// The centroid of a named selection at each frame that holds some of it.
Status selection_centroids(const Store& store, const std::string& selection,
                           std::map<int64_t, Eigen::Vector3d>* out);

// Pastes the samples of `source` (those of its selection `selection`, or all if "") into
// `dest`, mapped by options.map after converting the source's scene units to the dest's
// (units_per_metre), with new ids. The copies carry no selection bits but
// options.select_as. `source` may be `dest` itself.
Status paste_samples(const Store& source, const std::string& selection, Store* dest,
                     const EditOptions& options, EditStats* stats);

// Inserts new samples (compositing media, ops/media.h): produce(emit) calls emit once per
// sample, its time a store frame's; each is mapped by options.map and options.animate,
// and gets a new id, options.select_as and one new object (`*object`, whose to-capture
// map is all zeros: no capture camera saw it). One store transaction; `what` is its meta.
using SampleSink = std::function<Status(const Hypersurfel&)>;
Status insert_samples(Store* dest, const std::string& what,
                      const std::function<Status(const SampleSink&)>& produce,
                      const EditOptions& options, uint32_t* object, EditStats* stats);

}  // namespace hv
