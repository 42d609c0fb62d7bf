// Undo to an earlier store version (jobs/history.h).
#include "jobs/history.h"

#include <memory>
#include <nlohmann/json.hpp>

#include "store/store.h"

namespace hv {

Status revert_store(Env* env, const std::string& path, uint64_t to, RevertResult* out) {
  std::unique_ptr<Store> store;
  HV_RETURN_IF_ERROR(
      Store::open(env ? env : Env::posix(), path, OpenMode::kWriter, 1 << 20, &store));
  if (store->pending_txn()) {
    return Status::busy(
        path + ": an unfinished '" + store->pending_txn()->kind +
        "' transaction is pending; finish it (hv run --resume, hv ingest) or discard it first");
  }
  const uint64_t from = store->version();
  Store::Txn txn;  // aborted unless committed
  HV_RETURN_IF_ERROR(store->begin("revert", "", &txn));
  store->set_commit_note(nlohmann::json{{"op", "revert"}, {"to", to}, {"from", from}}.dump());
  HV_RETURN_IF_ERROR(store->revert_to(to));
  HV_RETURN_IF_ERROR(txn.commit());
  out->previous = from;
  out->version = store->version();
  return Status::ok();
}

}  // namespace hv
