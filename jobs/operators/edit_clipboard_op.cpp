// edit.copy and edit.cut: a named selection into a named clipboard kept with the store
// (paper Sect. 5: cut, copy and paste). A clipboard is a store of its own in
// STORE/clipboard/NAME; copying replaces its content in one transaction of that store,
// and cut then deletes the selection in one transaction of the job's store.
#include <filesystem>

#include "jobs/operators/edit_ops.h"

namespace hv {
namespace {

class ClipboardOp final : public Operator {
 public:
  explicit ClipboardOp(bool cut) : cut_(cut) {
    using T = OptionType;
    spec_.name = cut ? "edit.cut" : "edit.copy";
    spec_.help =
        cut ? "Cut a named selection into a named clipboard kept with the store "
              "(STORE/clipboard/NAME), "
              "then delete it from the store; edit.paste puts it back, here or in another store."
            : "Copy a named selection into a named clipboard kept with the store "
              "(STORE/clipboard/NAME), "
              "replacing what the clipboard held; edit.paste puts it into this store or another.";
    spec_.options = {
        {"selection", T::kString, "", "the selection to copy", true},
        {"clipboard", T::kString, "", "the clipboard's name (letters, digits, - _ .)", true}};
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }
  Status check_step(const JobStep& s) const override {
    return check_clipboard_name(s, "clipboard");
  }
  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    return need_selection(s, "selection", *ctx);
  }
  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    const std::string path = clipboard_path(ctx.store->path(), s.text("clipboard"));
    std::unique_ptr<Store> clip;
    Env* env = ctx.env;
    Status r = Store::exists(env, path)
                   ? Store::open(env, path, OpenMode::kWriter, ctx.cache_bytes / 4, &clip)
                   : Store::create(env, path, ctx.store->options(), ctx.cache_bytes / 4, &clip);
    if (!r.is_ok()) return step_status(s, "clipboard", r);
    clip->set_commit_note(s.op + " of '" + s.text("selection") + "' from " + ctx.store->path());
    // The clipboard's content is replaced; the job's own store (below) never is.
    EditOptions into_clipboard;
    into_clipboard.replace_all = true;
    into_clipboard.buffer_bytes = ctx.mem_bytes / 4;
    into_clipboard.on_tiles = tile_progress(ctx, "copying");
    EditStats st;
    // The clipboard records the store's rig in its own transaction first, so pasting it
    // back keeps view-dependent texturing (edit.h: same rig).
    if (clip->rig().empty() && !ctx.store->rig().empty()) {
      Store::Txn txn;  // aborted unless committed
      r = clip->begin("rig", "{}", &txn);
      if (r.is_ok()) r = clip->set_rig(ctx.store->rig());
      if (r.is_ok()) r = txn.commit();
      if (!r.is_ok()) return step_status(s, "clipboard", r);
    }
    r = paste_samples(*ctx.store, s.text("selection"), clip.get(), into_clipboard, &st);
    if (!r.is_ok()) return step_status(s, "selection", r);
    report_edit(st, report);
    if (!cut_) return Status::ok();
    // Then the selection alone leaves the job's store: every other sample and selection
    // stays (tests/jobs/edit_contract_test.cpp).
    EditOptions from_store;
    from_store.buffer_bytes = ctx.mem_bytes / 4;
    from_store.on_tiles = tile_progress(ctx, "deleting");
    r = edit_selection(ctx.store, s.text("selection"), EditAction::kDelete, from_store, &st);
    return r.is_ok() ? r : step_status(s, "selection", r);
  }

 private:
  bool cut_;
};

}  // namespace

const Operator* edit_copy_operator() {
  static const ClipboardOp op(false);
  return &op;
}

const Operator* edit_cut_operator() {
  static const ClipboardOp op(true);
  return &op;
}

std::string clipboard_path(const std::string& store, const std::string& name) {
  return (std::filesystem::path(store) / "clipboard" / name).string();
}

Status check_clipboard_name(const JobStep& s, const std::string& option) {
  const std::string& n = s.text(option);
  bool ok = !n.empty() && n != "." && n != "..";
  for (char c : n)
    ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.');
  return ok ? Status::ok()
            : step_error(s, option, "'" + n + "' is not a clipboard name (letters, digits, - _ .)");
}

void report_edit(const EditStats& st, StepReport* report) {
  report->samples = st.selected;
  report->tiles_read = st.tiles_read;
}

}  // namespace hv
