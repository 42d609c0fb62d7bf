// libFuzzer: a store's manifest replayed by Store::open (read-only, then as writer) and
// check_store, over the seed store's segments (tests/fuzz/seed_store.h) in memory. Seeds:
// tests/fuzz/corpus/manifest (the seed store's manifest as format 5 wrote it, and as format 6
// writes it: seed-store-v6.manifest, block lists packed).
#include <string>
#include <vector>

#include "store/check.h"
#include "store/store.h"
#include "tests/fuzz/seed_store.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = "/s";
  std::unique_ptr<hv::Env> env = hv::seed_store(path);
  std::vector<std::string> names;
  hv::seed_ok(env->list_dir(path, &names));
  for (const std::string& n : names) {
    if (n.rfind("MANIFEST-", 0) != 0) continue;
    std::unique_ptr<hv::WritableFile> w;
    hv::seed_ok(env->new_writable_file(path + "/" + n, false, &w));
    hv::seed_ok(w->append(std::string_view(reinterpret_cast<const char*>(data), size)));
    hv::seed_ok(w->close());
  }
  std::unique_ptr<hv::Store> store;
  if (hv::Store::open(env.get(), path, hv::OpenMode::kReadOnly, 1 << 20, &store).is_ok()) {
    for (const hv::TileKey& k : store->tile_keys()) {
      hv::TileCache::Handle h;
      (void)store->read_tile(k, &h);
    }
  }
  store.reset();
  hv::CheckReport rep;
  (void)hv::check_store(env.get(), path, &rep);
  if (hv::Store::open(env.get(), path, hv::OpenMode::kWriter, 1 << 20, &store).is_ok())
    store.reset();
  return 0;
}
