// edit.paste: a clipboard, or the samples of another store (compositing of scenes, paper
// Sect. 5), into the job's store under a 4D transform, with new ids.
#include "jobs/operators/edit_ops.h"
#include "jobs/operators/support/transform_options.h"

namespace hv {
namespace {

class PasteOp final : public Operator {
 public:
  PasteOp() {
    using T = OptionType;
    spec_ = {
        "edit.paste",
        "Paste a clipboard of this store, or the samples of another store (another capture: "
        "compositing), "
        "into the job's store under a 4D transform. Pasted samples get new ids and join select_as; "
        "scene "
        "units are converted. One store transaction.",
        {
            {"clipboard", T::kString, "", "a clipboard of the job's store (edit.copy / edit.cut)"},
            {"from", T::kString, "", "instead: another store's folder"},
            {"selection", T::kString, "",
             "from: paste only this selection of that store (default: all of it)"},
            {"select_as", T::kString, "", "the pasted samples form (or join) this selection"},
        }};
    add_transform_options(&spec_.options);
  }
  OperatorPhase phase() const override { return OperatorPhase::kStoreWrite; }
  Status check_step(const JobStep& s) const override {
    if (s.text("clipboard").empty() == s.text("from").empty()) {
      return step_error(s, "clipboard",
                        "give one source: clipboard = \"NAME\" or from = \"other.hv\"");
    }
    if (!s.text("clipboard").empty()) HV_RETURN_IF_ERROR(check_clipboard_name(s, "clipboard"));
    if (!s.text("clipboard").empty() && !s.text("selection").empty()) {
      return step_error(s, "selection", "a clipboard is pasted whole; selection goes with from");
    }
    if (!s.text("follow").empty()) {
      return step_error(s, "follow",
                        "follow is for edit.transform and edit.clone: paste, then transform the "
                        "pasted selection with follow");
    }
    return check_transform_options(s);
  }
  Status check_inputs(const JobStep& s, CheckContext* ctx) const override {
    HV_RETURN_IF_ERROR(add_new_selection(s, "select_as", true, ctx));
    if (!s.text("from").empty() && !Store::exists(Env::posix(), s.text("from"))) {
      return step_error(s, "from", "no store at '" + s.text("from") + "'");
    }
    return Status::ok();
  }
  std::vector<std::string> other_stores(const JobStep& s) const override {
    if (s.text("from").empty()) return {};
    return {s.text("from")};
  }
  Status write_store(const JobStep& s, const WriteContext& ctx, StepReport* report) const override {
    const bool clip = !s.text("clipboard").empty();
    const std::string path =
        clip ? clipboard_path(ctx.store->path(), s.text("clipboard")) : s.text("from");
    const std::string option = clip ? "clipboard" : "from";
    if (clip && !Store::exists(ctx.env, path)) {
      return step_error(s, option,
                        "no clipboard '" + s.text("clipboard") + "' in " + ctx.store->path() +
                            " (edit.copy or edit.cut makes one)");
    }
    std::unique_ptr<Store> source;
    Status r = Store::open(ctx.env, path, OpenMode::kReadOnly, ctx.cache_bytes / 4, &source);
    if (!r.is_ok()) return step_status(s, option, r);
    EditOptions o;
    o.map = transform_of(s, ctx.store->options().grid.fps);
    HV_RETURN_IF_ERROR(animation_of(s, *ctx.store, o.map, &o.animate));
    o.select_as = s.text("select_as");
    o.buffer_bytes = ctx.mem_bytes / 4;
    o.on_tiles = tile_progress(ctx, "pasting");
    EditStats st;
    r = paste_samples(*source, s.text("selection"), ctx.store, o, &st);
    if (!r.is_ok()) return step_status(s, s.text("selection").empty() ? option : "selection", r);
    report_edit(st, report);
    return Status::ok();
  }
};

}  // namespace

const Operator* edit_paste_operator() {
  static const PasteOp op;
  return &op;
}

}  // namespace hv
