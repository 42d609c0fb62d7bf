#pragma once
// Store::Replay, what Store::load applies the manifest's records with (internal to store/).
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "store/src/manifest_log.h"
#include "store/src/manifest_record.h"
#include "store/store.h"

namespace hv {

// The records of one manifest applied in order: the header sets the store's options, a
// begin opens a transaction, its checkpoints merge into it, its commit makes a version
// (its abort forgets it); what is still open at the end is the pending transaction.
// Repair (a non-null RepairReport) keeps a whole prefix of the history: a transaction
// damage fell inside is dropped, and so is every one committed after it, each named in
// the report.
class Store::Replay {
 public:
  Replay(Store* store, std::string mpath, RepairReport* salvage);
  // Applies one record; Corruption naming its offset when it is damaged or out of place.
  Status apply(const ManifestRecord& r);
  // Repair: damage came before the next record, so every open transaction is not intact.
  void taint_open();
  // Repair: the record `apply` refused is skipped, and its transaction no longer intact.
  void skip(const ManifestRecord& r, const Status& why);
  // Makes the replayed version current and the open transaction pending. `damage_at_end`:
  // the manifest's last bytes were damaged (repair drops what was still open).
  Status finish(bool damage_at_end);

 private:
  struct OpenTxn {
    PendingTxn info;
    VersionEdit edit;                 // its checkpoints, merged
    std::vector<std::string> packed;  // their packed block lists (see Store::committed)
    bool has_history = false;         // a snapshot: it carries the versions before it
    std::vector<StoreVersion> history;
    bool tainted = false;  // repair: damage fell inside it, so it is not intact
  };
  Status damaged(const ManifestRecord& r, const std::string& what) const;
  Status header(const ManifestRecord& r, const HeaderRecord& h);
  Status begin(const ManifestRecord& r, const BeginRecord& b);
  Status checkpoint(const ManifestRecord& r, CheckpointRecord* c);
  Status commit(const ManifestRecord& r, const CommitRecord& cm);
  // Repair: what is dropped, and why, in the report.
  void drop(const OpenTxn& t, const std::string& why);
  void settle_unfinished(bool damage_at_end);

  Store* store_;
  std::string mpath_;
  RepairReport* salvage_;
  std::map<uint64_t, OpenTxn> open_;
  Version work_;  // the latest version, as replay builds it
  bool have_header_ = false;
  // Repair: the first committed transaction dropped. Every later one read the store it
  // left (an edit starts from the latest version, rewrites tiles that hold its samples),
  // so each is dropped too.
  std::optional<uint64_t> first_dropped_;
};

}  // namespace hv
