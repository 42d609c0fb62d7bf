// hv log: the store's versions, oldest first, each with the step that made it.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "jobs/cli/commands.h"
#include "store/store.h"

namespace hv::cli {
namespace {

int run_log(const std::string& path, bool as_json) {
  std::unique_ptr<Store> store;
  Status s = Store::open(Env::posix(), path, OpenMode::kReadOnly, 1 << 20, &store);
  if (!s.is_ok()) return report_error("log", s);
  using json = nlohmann::json;
  json all = json::array();
  for (const StoreVersion& v : store->history()) {
    json note = json::parse(v.note, nullptr, false);
    if (as_json) {
      all.push_back({{"version", v.version},
                     {"kind", v.kind},
                     {"readable", v.readable},
                     {"note", note.is_discarded() ? json(v.note) : note}});
      continue;
    }
    std::string what = v.note;
    if (note.is_object() && note.contains("job")) {
      what = note.value("op", "") + " (step " + std::to_string(note.value("step", 0)) + " of " +
             note.value("job", "") + ")";
      if (note.contains("options") && !note["options"].empty()) {
        std::string o = note["options"].dump();
        if (o.size() > 160) o = o.substr(0, 157) + "...";  // all of it: hv log --json
        what += " " + o;
      }
    } else if (note.is_object() && v.kind == "ingest" && note.contains("capture")) {
      const json f = note.value("frames", json::array());
      what = note.value("capture", "");
      if (f.is_array() && f.size() == 2) what += ", frames " + f[0].dump() + "-" + f[1].dump();
    } else if (note.is_object() && note.value("op", "") == "revert") {
      what = "hv revert: reads as version " + std::to_string(note.value("to", 0));
    }
    if (!v.readable) what += "  [dropped by hv compact]";
    if (v.version == store->version()) what += "  (latest)";
    std::printf("%6llu  %-8s %s\n", static_cast<unsigned long long>(v.version), v.kind.c_str(),
                what.c_str());
  }
  if (as_json) std::printf("%s\n", all.dump(2).c_str());
  return 0;
}

}  // namespace

void add_log(CLI::App& app, int* rc) {
  auto* cmd = app.add_subcommand(
      "log", "List a store's versions, oldest first, with the job step that made each");
  auto store = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  cmd->add_option("STORE", *store, "Store folder")->required();
  cmd->add_flag("--json", *as_json, "Print as JSON");
  cmd->callback([=] { *rc = run_log(*store, *as_json); });
}

}  // namespace hv::cli
