#pragma once
// Undo and redo over a store's versions, for every front end (hv revert, hv serve): a
// revert is itself a new version that reads as an earlier one, so it can be undone in
// turn; nothing is removed (hv compact does that).

#include <cstdint>
#include <string>

#include "store/base/status.h"

namespace hv {

class Env;

struct RevertResult {
  uint64_t previous = 0;  // the version before the revert
  uint64_t version = 0;   // the new version, which reads as `to`
};

// Makes a new version of the store at `path` that reads as version `to`, as one store
// transaction. Busy while another writer holds the store or a transaction is pending.
Status revert_store(Env* env, const std::string& path, uint64_t to, RevertResult* out);

}  // namespace hv
