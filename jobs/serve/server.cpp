// hv serve's HTTP server (jobs/serve/server.h), on cpp-httplib.
#include "jobs/serve/server.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>

#include "jobs/history.h"
#include "jobs/job.h"
#include "jobs/operators/support/cut_sessions.h"
#include "jobs/runner.h"
#include "jobs/serve/editor_job.h"
#include "jobs/serve/preview.h"
#include "store/base/log.h"
#include "store/env.h"

// Last: it brings <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace hv {
namespace {

using json = nlohmann::json;

std::string random_token() {
  std::random_device rd;  // /dev/urandom on Linux
  static const char* hex = "0123456789abcdef";
  std::string t;
  for (int i = 0; i < 32; ++i) t += hex[rd() % 16];
  return t;
}

bool same_token(const std::string& a, const std::string& b) {  // constant time
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

int http_status(const Status& s) {
  switch (s.code()) {
    case StatusCode::kInvalidArgument:
    case StatusCode::kNotFound:
      return 400;
    case StatusCode::kBusy:
      return 409;
    case StatusCode::kOutOfMemory:
      return 507;
    default:
      return 500;
  }
}

std::string code_name(const Status& s) {
  switch (s.code()) {
    case StatusCode::kInvalidArgument:
      return "invalid_argument";
    case StatusCode::kNotFound:
      return "not_found";
    case StatusCode::kBusy:
      return "busy";
    case StatusCode::kOutOfMemory:
      return "out_of_memory";
    case StatusCode::kCorruption:
      return "damaged";
    case StatusCode::kIOError:
      return "io_error";
    default:
      return "error";
  }
}

void send_error(httplib::Response& res, const Status& s) {
  res.status = http_status(s);
  res.set_content(json{{"error", s.message()}, {"code", code_name(s)}}.dump(), "application/json");
}

void send_json(httplib::Response& res, const json& j) {
  res.set_content(j.dump(), "application/json");
}

void send_png(httplib::Response& res, const std::string& png, double seconds) {
  res.set_header("X-HV-Render-Ms", std::to_string(static_cast<int>(seconds * 1000 + 0.5)));
  res.set_header("Cache-Control", "no-store");
  res.set_content(png, "image/png");
}

// A request body: a JSON object whose keys are all in `known`.
Status body_of(const httplib::Request& req, const std::vector<std::string>& known, json* out) {
  json j = json::parse(req.body, nullptr, false);
  if (j.is_discarded()) return Status::invalid_argument("the request body is not JSON");
  if (!j.is_object()) return Status::invalid_argument("the request body must be a JSON object");
  for (const auto& [k, v] : j.items()) {
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string list;
      for (const std::string& n : known) list += (list.empty() ? "" : ", ") + n;
      return Status::invalid_argument("unknown key '" + k + "' (" + list + ")");
    }
  }
  *out = std::move(j);
  return Status::ok();
}

}  // namespace

struct EditorServer::Impl {
  ServeOptions opt;
  httplib::Server http;
  int port = 0;
  std::unique_ptr<Preview> preview;
  std::unique_ptr<EditorJob> job;
  std::mutex write_mu;  // one Apply, undo or redo at a time
  // The last cut's graph, kept for the next cut that changes only its strokes; dropped by
  // every other write (the memory is the Apply's: at most a quarter of --mem).
  CutSessions cut_sessions;
  std::mutex job_mu;  // the editor job's state
  std::mutex progress_mu;
  std::condition_variable progress_cv;  // progress changed, or the server stops
  uint64_t progress_seq = 0;            // counts the changes
  bool stopping = false;
  std::atomic<int> event_streams{0};
  std::atomic<bool> cancel{false};  // the page asked to stop what runs
  json progress = json{{"busy", false}};
  std::string temp_dir;

  std::vector<std::string> allowed_hosts() const {
    const std::string p = ":" + std::to_string(port);
    std::vector<std::string> h = {"127.0.0.1" + p, "localhost" + p, "[::1]" + p};
    if (opt.bind != "127.0.0.1")
      h.push_back((opt.bind.find(':') != std::string::npos ? "[" + opt.bind + "]" : opt.bind) + p);
    for (const std::string& name : opt.allow_hosts) h.push_back(name + p);
    if (opt.bind == "0.0.0.0" || opt.bind == "::") {
      char name[256] = {};
      if (gethostname(name, sizeof name - 1) == 0 && name[0]) h.push_back(std::string(name) + p);
    }
    return h;
  }

  // Refuses requests without the token, or from another Host or Origin.
  httplib::Server::HandlerResponse guard(const httplib::Request& req,
                                         httplib::Response& res) const {
    const std::vector<std::string> hosts = allowed_hosts();
    const std::string host = req.get_header_value("Host");
    if (std::find(hosts.begin(), hosts.end(), host) == hosts.end()) {
      res.status = 403;
      res.set_content(json{{"error", "refused: Host '" + host + "' is not the served address"},
                           {"code", "forbidden"}}
                          .dump(),
                      "application/json");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.has_header("Origin")) {
      const std::string origin = req.get_header_value("Origin");
      bool ok = false;
      for (const std::string& h : hosts) ok = ok || origin == "http://" + h;
      if (!ok) {
        res.status = 403;
        res.set_content(json{{"error", "refused: Origin '" + origin + "' is not the served page"},
                             {"code", "forbidden"}}
                            .dump(),
                        "application/json");
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    const std::string token = req.has_header("X-HV-Token") ? req.get_header_value("X-HV-Token")
                                                           : req.get_param_value("token");
    if (!same_token(token, opt.token)) {
      res.status = 403;
      res.set_content(
          json{{"error", "refused: no valid session token (open the URL hv serve printed)"},
               {"code", "forbidden"}}
              .dump(),
          "application/json");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  }

  json state() {
    std::lock_guard<std::mutex> lock(job_mu);
    json out = json{{"store", opt.store},
                    {"job", job->path()},
                    {"can_undo", job->can_undo()},
                    {"can_redo", job->can_redo()},
                    {"steps", job->steps_json()}};
    preview->read([&](const Store& s, const Capture* c, const Bounds4& b) {
      json cams = json::array();
      for (const CaptureCamera& cc : c ? c->cameras : std::vector<CaptureCamera>()) {
        const Camera& k = cc.camera;
        json K = json::array(), Rt = json::array();
        for (int r = 0; r < 3; ++r) {
          for (int q = 0; q < 3; ++q) K.push_back(k.K(r, q));
          for (int q = 0; q < 3; ++q) Rt.push_back(k.R(r, q));
          Rt.push_back(k.t(r));
        }
        cams.push_back({{"name", k.name},
                        {"width", k.width},
                        {"height", k.height},
                        {"K", K},
                        {"world_to_camera", Rt},
                        {"bottom_left_origin", k.bottom_left_origin}});
      }
      json sels = json::array();
      for (const auto& [name, info] : s.selections())
        sels.push_back({{"name", name}, {"samples", info.count}});
      json history = json::array();
      for (const StoreVersion& v : s.history()) {
        json note = json::parse(v.note, nullptr, false);
        history.push_back({{"version", v.version},
                           {"kind", v.kind},
                           {"note", note.is_discarded() ? json(v.note) : note}});
      }
      out["frames"] = {*s.frames().begin(), *s.frames().rbegin()};
      out["fps"] = s.options().grid.fps;
      out["units_per_metre"] = s.options().units_per_metre;
      out["bounds"] = {b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]};
      out["cameras"] = cams;
      out["selections"] = sels;
      out["version"] = s.version();
      out["history"] = history;
    });
    return out;
  }

  void set_progress(const json& p) {
    {
      std::lock_guard<std::mutex> lock(progress_mu);
      progress = p;
      ++progress_seq;
    }
    progress_cv.notify_all();
  }

  // At most this many /api/events streams at once: each holds one of the server's threads.
  static constexpr int kMaxEventStreams = 4;

  // /api/events: the progress as server-sent events, one `data:` line of JSON (as
  // /api/progress gives it) each time it changes, the latest only when changes come faster
  // than the page reads them, and a comment every 10 s so a lost page is noticed.
  void event_stream(httplib::Response& res) {
    if (event_streams.fetch_add(1) >= kMaxEventStreams) {
      --event_streams;
      return send_error(res, Status::busy("too many progress streams are open (at most " +
                                          std::to_string(kMaxEventStreams) + ")"));
    }
    res.set_header("Cache-Control", "no-store");
    uint64_t seen = ~uint64_t{0};
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, seen](size_t, httplib::DataSink& sink) mutable {
          std::unique_lock<std::mutex> lock(progress_mu);
          progress_cv.wait_for(lock, std::chrono::seconds(10),
                               [&] { return stopping || progress_seq != seen; });
          if (stopping) {
            lock.unlock();
            sink.done();
            return true;
          }
          std::string event = ": still here\n\n";
          if (progress_seq != seen) {
            seen = progress_seq;
            event = "data: " + progress.dump() + "\n\n";
          }
          lock.unlock();
          return sink.is_writable() && sink.write(event.data(), event.size());
        },
        [this](bool) { --event_streams; });
  }

  void stop() {
    {
      std::lock_guard<std::mutex> lock(progress_mu);
      stopping = true;
    }
    progress_cv.notify_all();
    http.stop();
  }

  // A job of the page's, run by the job runner as hv run runs it (writes_only: its store
  // writes alone), under the Apply budget, its progress shown as `what`.
  Status run_editor_job(const std::string& name, const std::string& text, bool writes_only,
                        const std::string& what, RunReport* report, bool cut = false) {
    Job parsed;
    HV_RETURN_IF_ERROR(parse_job_text(name, text, {}, &parsed));
    RunOptions ro;
    ro.mem_bytes = apply_bytes();
    if (cut) ro.cut_sessions = &cut_sessions;
    ro.writes_only = writes_only;
    ro.journal = temp_dir + "/run.journal";
    std::error_code ec;
    std::filesystem::remove(ro.journal, ec);
    ro.on_step_progress = [this](const std::string& phase, long done, long total,
                                 const std::string& unit) {
      set_progress(json{{"busy", true},
                        {"what", phase},
                        {"done", done},
                        {"total", total},
                        {"unit", unit},
                        {"cancellable", true}});
    };
    ro.cancelled = [this] { return cancel.load(); };
    ro.on_progress = [this, what](int done, int total) {
      set_progress(json{{"busy", true},
                        {"what", what},
                        {"done", done},
                        {"total", total},
                        {"unit", "frames"},
                        {"cancellable", true}});
    };
    set_progress(json{{"busy", true}, {"what", what}, {"cancellable", true}});
    const Status s = run_job(parsed, ro, report);
    std::filesystem::remove(ro.journal, ec);
    set_progress(json{{"busy", false}});
    return s;
  }

  // One write at a time (an Apply, a render, an undo or redo): busy while another runs.
  // Any write but a lone cut drops the kept cut session first, whose memory it may need.
  Status take_write(std::unique_lock<std::mutex>* w, bool lone_cut = false) {
    *w = std::unique_lock<std::mutex>(write_mu, std::try_to_lock);
    if (!w->owns_lock())
      return Status::busy("another action is still running; wait for it to finish");
    if (!lone_cut) cut_sessions.clear();
    return Status::ok();
  }

  Status apply(const json& steps, json* result) {
    std::unique_lock<std::mutex> w;
    const bool lone_cut = steps.is_array() && steps.size() == 1 && steps[0].is_object() &&
                          steps[0].value("op", json()) == "ops.select.graphcut";
    HV_RETURN_IF_ERROR(take_write(&w, lone_cut));
    std::string text;
    json resolved;
    {
      std::lock_guard<std::mutex> lock(job_mu);
      HV_RETURN_IF_ERROR(job->prepare(steps, preview->capture(), &text, &resolved));
    }
    const uint64_t before = preview->version();
    RunReport report;
    cancel = false;
    const Status s =
        run_editor_job("<editor>", text, true,
                       "applying " + std::to_string(steps.size()) + " step(s)", &report, lone_cut);
    HV_RETURN_IF_ERROR(preview->reopen());
    if (cancel.exchange(
            false)) {  // what committed before the cancel is taken back: the store as it was
      if (preview->version() != before) {
        RevertResult r;
        HV_RETURN_IF_ERROR(revert_store(Env::posix(), opt.store, before, &r));
        HV_RETURN_IF_ERROR(preview->reopen());
      }
      return Status::busy("cancelled: the store reads as it did before (version " +
                          std::to_string(before) + ")");
    }
    if (!s.is_ok()) return s;
    const uint64_t after = preview->version();
    json details = json::array();
    for (const StepReport& r : report.steps) {
      details.push_back(
          {{"op", r.op},
           {"seconds", r.seconds},
           {"details", r.details.empty() ? json() : json::parse(r.details, nullptr, false)}});
    }
    {
      std::lock_guard<std::mutex> lock(job_mu);
      job->commit(resolved, before, after);
    }
    *result = json{{"version", after}, {"steps", details}, {"seconds", report.seconds}};
    return Status::ok();
  }

  // The render panel's step, run as hv run runs it (every frame of the store), then kept
  // in the job.
  Status render(const json& step, json* result) {
    std::unique_lock<std::mutex> w;
    HV_RETURN_IF_ERROR(take_write(&w));
    std::string text;
    json resolved;
    {
      std::lock_guard<std::mutex> lock(job_mu);
      HV_RETURN_IF_ERROR(job->prepare_render(step, &text, &resolved));
    }
    RunReport report;
    cancel = false;
    const Status s =
        run_editor_job("<render>", text, false,
                       "rendering " + resolved["options"]["output"].get<std::string>(), &report);
    if (cancel.exchange(false))
      return Status::busy("cancelled: the frames rendered so far are kept");
    HV_RETURN_IF_ERROR(s);
    json outputs = json::array();
    for (const StepReport& r : report.steps) {
      for (const std::string& o : r.outputs) outputs.push_back(o);
    }
    {
      std::lock_guard<std::mutex> lock(job_mu);
      job->commit_render(resolved);
    }
    *result = json{{"outputs", outputs}, {"seconds", report.seconds}};
    return Status::ok();
  }

  // The memory an Apply or a render runs under: half of --mem (the views hold the rest).
  size_t apply_bytes() const { return opt.mem_bytes / 2; }

  Status undo_redo(bool undo, json* result) {
    std::unique_lock<std::mutex> w;
    HV_RETURN_IF_ERROR(take_write(&w));
    uint64_t to = 0;
    {
      std::lock_guard<std::mutex> lock(job_mu);
      if (undo ? !job->can_undo() : !job->can_redo()) {
        return Status::invalid_argument(undo ? "nothing to undo" : "nothing to redo");
      }
      to = undo ? job->undo_target() : job->redo_target();
    }
    RevertResult r;
    HV_RETURN_IF_ERROR(revert_store(Env::posix(), opt.store, to, &r));
    HV_RETURN_IF_ERROR(preview->reopen());
    {
      std::lock_guard<std::mutex> lock(job_mu);
      if (undo)
        job->undone();
      else
        job->redone();
    }
    *result = json{{"version", r.version}, {"reads_as", to}};
    return Status::ok();
  }

  void routes() {
    http.set_payload_max_length(opt.max_body_bytes);
    http.set_pre_routing_handler(
        [this](const httplib::Request& req, httplib::Response& res) { return guard(req, res); });
    for (const PageFile* f = page_files(); f->name; ++f) {
      const std::string path =
          std::string("/") + (std::string(f->name) == "index.html" ? "" : f->name);
      http.Get(path, [this, f](const httplib::Request&, httplib::Response& res) {
        std::string text = f->text;
        for (size_t p = text.find("@TOKEN@"); p != std::string::npos; p = text.find("@TOKEN@", p)) {
          text.replace(p, 7, opt.token);
        }
        res.set_header("Cache-Control", "no-store");
        res.set_header("Content-Security-Policy",
                       "default-src 'self'; img-src 'self' blob:; style-src 'self'");
        res.set_content(text, f->type);
      });
    }
    http.Get("/api/state",
             [this](const httplib::Request&, httplib::Response& res) { send_json(res, state()); });
    http.Get("/api/ops", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(operators_json(), "application/json");
    });
    http.Get("/api/job", [this](const httplib::Request&, httplib::Response& res) {
      std::lock_guard<std::mutex> lock(job_mu);
      res.set_content(job->toml(), "text/plain; charset=utf-8");
    });
    http.Get("/api/progress", [this](const httplib::Request&, httplib::Response& res) {
      std::lock_guard<std::mutex> lock(progress_mu);
      send_json(res, progress);
    });
    http.Get("/api/events",
             [this](const httplib::Request&, httplib::Response& res) { event_stream(res); });
    http.Post("/api/view", [this](const httplib::Request& req, httplib::Response& res) {
      json b;
      Status s = body_of(req, {"frame", "view", "mode", "selection", "draft"}, &b);
      ViewSpec view;
      ViewMode mode = ViewMode::kPlain;
      int frame = 0;
      std::string selection;
      if (s.is_ok()) s = view_from_json(b.value("view", json()), &view);
      if (s.is_ok()) {
        if (!b.contains("frame") || !b["frame"].is_number_integer())
          s = Status::invalid_argument("'frame' must be an integer");
        else
          frame = b["frame"].get<int>();
      }
      if (s.is_ok() && b.contains("mode") &&
          (!b["mode"].is_string() || !view_mode_named(b["mode"].get<std::string>(), &mode))) {
        s = Status::invalid_argument("'mode' must be plain, selection, mask, depth or ids");
      }
      if (s.is_ok() && b.contains("selection")) {
        if (!b["selection"].is_string())
          s = Status::invalid_argument("'selection' must be a string");
        else
          selection = b["selection"].get<std::string>();
      }
      std::string png;
      double seconds = 0;
      // A draft while the camera moves: from about opt.draft_samples of the frame's samples.
      const bool draft =
          s.is_ok() && b.contains("draft") && b["draft"].is_boolean() && b["draft"].get<bool>();
      if (s.is_ok() && b.contains("draft") && !b["draft"].is_boolean())
        s = Status::invalid_argument("'draft' must be true or false");
      if (s.is_ok())
        s = preview->render_png(view, frame, mode, selection, &png, &seconds,
                                draft ? opt.draft_samples : 0);
      if (!s.is_ok()) return send_error(res, s);
      send_png(res, png, seconds);
    });
    // Where a selection is at a frame (the page's transform handles).
    http.Post("/api/selection_centre", [this](const httplib::Request& req, httplib::Response& res) {
      json b;
      Status s = body_of(req, {"selection", "frame"}, &b);
      if (s.is_ok() && !(b.contains("selection") && b["selection"].is_string())) {
        s = Status::invalid_argument("'selection' must be a string");
      }
      if (s.is_ok() && !(b.contains("frame") && b["frame"].is_number_integer())) {
        s = Status::invalid_argument("'frame' must be an integer");
      }
      double c[3] = {0, 0, 0};
      uint64_t n = 0;
      if (s.is_ok())
        s = preview->selection_centre(b["selection"].get<std::string>(), b["frame"].get<int>(), c,
                                      &n);
      if (!s.is_ok()) return send_error(res, s);
      send_json(res, json{{"centre", {c[0], c[1], c[2]}}, {"samples", n}});
    });
    // An edit's result before it is applied (Preview::render_edit_preview_png).
    http.Post("/api/preview_edit", [this](const httplib::Request& req, httplib::Response& res) {
      json b;
      Status s = body_of(req, {"frame", "view", "step"}, &b);
      ViewSpec view;
      if (s.is_ok()) s = view_from_json(b.value("view", json()), &view);
      if (s.is_ok() && !(b.contains("frame") && b["frame"].is_number_integer())) {
        s = Status::invalid_argument("'frame' must be an integer");
      }
      if (s.is_ok() && !(b.contains("step") && b["step"].is_object() && b["step"].contains("op") &&
                         b["step"]["op"].is_string())) {
        s = Status::invalid_argument("'step' must be an object {op, options}");
      }
      std::string png;
      double seconds = 0;
      if (s.is_ok()) {
        json step = b["step"];
        step.erase("comment");
        s = preview->render_edit_preview_png(view, b["frame"].get<int>(), step_toml(step), &png,
                                             &seconds);
      }
      if (!s.is_ok()) return send_error(res, s);
      send_png(res, png, seconds);
    });
    // The oblique space-time slice of a line drawn in a capture camera's view (Sect. 3.2).
    http.Post("/api/slice_view", [this](const httplib::Request& req, httplib::Response& res) {
      json b;
      Status s = body_of(req, {"slice", "width", "height", "mode", "selection"}, &b);
      LineSliceSpec line;
      int w = 0, h = 0;
      ViewMode mode = ViewMode::kPlain;
      std::string selection;
      if (s.is_ok()) {
        try {
          const json& l = b.at("slice");
          for (const auto& [k, v] : l.items()) {
            if (k != "camera" && k != "from" && k != "to" && k != "thickness" &&
                k != "time_scale") {
              throw std::runtime_error("slice: unknown key '" + k +
                                       "' (camera, from, to, thickness, time_scale)");
            }
          }
          line.camera = l.at("camera").get<std::string>();
          const auto from = l.at("from").get<std::vector<double>>(),
                     to = l.at("to").get<std::vector<double>>();
          if (from.size() != 2 || to.size() != 2)
            throw std::runtime_error("slice: from and to are [column, row]");
          line.from[0] = from[0], line.from[1] = from[1], line.to[0] = to[0], line.to[1] = to[1];
          line.thickness = l.value("thickness", line.thickness);
          line.time_scale = l.value("time_scale", line.time_scale);
          w = b.at("width").get<int>();
          h = b.at("height").get<int>();
          if (w < 1 || h < 1 || w > 8192 || h > 8192)
            throw std::runtime_error("width and height must be 1 to 8192");
          if (b.contains("mode") && !view_mode_named(b["mode"].get<std::string>(), &mode)) {
            throw std::runtime_error("'mode' must be plain, selection, mask, depth or ids");
          }
          selection = b.value("selection", "");
        } catch (const std::exception& e) {
          s = Status::invalid_argument(e.what());
        }
      }
      std::string png;
      double seconds = 0;
      if (s.is_ok())
        s = preview->render_line_slice_png(line, w, h, mode, selection, &png, &seconds);
      if (!s.is_ok()) return send_error(res, s);
      send_png(res, png, seconds);
    });
    // An action that changes the store or the job: its body's one key, its result and the
    // state after it.
    auto action = [this](const char* path, const char* key,
                         Status (Impl::*run)(const json&, json*)) {
      http.Post(path, [this, key, run](const httplib::Request& req, httplib::Response& res) {
        json b, out;
        Status s = body_of(req, {key}, &b);
        if (s.is_ok()) s = (this->*run)(b.value(key, json()), &out);
        if (!s.is_ok()) return send_error(res, s);
        out["state"] = state();
        send_json(res, out);
      });
    };
    action("/api/apply", "steps", &Impl::apply);
    action("/api/render", "step", &Impl::render);
    http.Post("/api/cancel", [this](const httplib::Request& req, httplib::Response& res) {
      json b;
      Status s = body_of(req, {}, &b);
      if (!s.is_ok()) return send_error(res, s);
      std::lock_guard<std::mutex> lock(progress_mu);
      const bool running = progress.value("busy", false);
      if (running) cancel = true;
      send_json(res, json{{"cancelling", running}});
    });
    for (const bool undo : {true, false}) {
      http.Post(undo ? "/api/undo" : "/api/redo",
                [this, undo](const httplib::Request& req, httplib::Response& res) {
                  json b, out;
                  Status s = body_of(req, {}, &b);
                  if (s.is_ok()) s = undo_redo(undo, &out);
                  if (!s.is_ok()) return send_error(res, s);
                  out["state"] = state();
                  send_json(res, out);
                });
    }
    http.Post("/api/save", [this](const httplib::Request& req, httplib::Response& res) {
      json b;
      Status s = body_of(req, {}, &b);
      if (s.is_ok()) {
        std::lock_guard<std::mutex> lock(job_mu);
        s = job->save(Env::posix());
      }
      if (!s.is_ok()) return send_error(res, s);
      send_json(res, json{{"saved", job->path()}});
    });
    http.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
          Status s = Status::io_error("internal error");
          try {
            std::rethrow_exception(ep);
          } catch (const std::bad_alloc&) {
            s = Status::out_of_memory("the request");
          } catch (const std::exception& e) {
            s = Status::io_error(std::string("internal error: ") + e.what());
          }
          send_error(res, s);
        });
  }
};

EditorServer::EditorServer() : impl_(new Impl) {}
EditorServer::~EditorServer() {
  if (impl_ && !impl_->temp_dir.empty()) {
    std::error_code ec;
    std::filesystem::remove_all(impl_->temp_dir, ec);
  }
}

Status EditorServer::create(const ServeOptions& options, std::unique_ptr<EditorServer>* out) {
  std::unique_ptr<EditorServer> s(new EditorServer());
  Impl& m = *s->impl_;
  m.opt = options;
  if (m.opt.token.empty()) m.opt.token = random_token();
  // --mem: the views hold up to three eighths (an eighth each for their tile cache, the
  // frame they show and its overlay copy) and the image; an Apply or a render runs under
  // half, as hv run --mem would.
  HV_RETURN_IF_ERROR(
      Preview::open(m.opt.store, m.opt.mem_bytes / 8, m.opt.mem_bytes / 8, &m.preview));
  std::filesystem::path job_path(m.opt.job);
  const std::string views =
      (job_path.parent_path() / (job_path.stem().string() + "-views")).string();
  m.job = std::make_unique<EditorJob>(m.opt.store, m.opt.job, views);
  if (m.opt.job_exists) HV_RETURN_IF_ERROR(m.job->load(m.opt.job));
  char tmpl[] = "/tmp/hv-serve-XXXXXX";
  if (!mkdtemp(tmpl)) return Status::io_error("cannot make a temporary folder in /tmp");
  m.temp_dir = tmpl;
  m.routes();
  *out = std::move(s);
  return Status::ok();
}

Status EditorServer::bind(int* port) {
  Impl& m = *impl_;
  if (m.opt.port == 0) {
    m.port = m.http.bind_to_any_port(m.opt.bind);
    if (m.port <= 0) return Status::io_error("cannot listen on " + m.opt.bind + " (any port)");
  } else {
    if (!m.http.bind_to_port(m.opt.bind, m.opt.port)) {
      return Status::io_error("cannot listen on " + m.opt.bind + ":" + std::to_string(m.opt.port) +
                              " (in use? leave --port out for a free one)");
    }
    m.port = m.opt.port;
  }
  *port = m.port;
  return Status::ok();
}

std::string EditorServer::url() const {
  const std::string host =
      impl_->opt.bind == "0.0.0.0" || impl_->opt.bind == "::" ? "127.0.0.1" : impl_->opt.bind;
  return "http://" + (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" +
         std::to_string(impl_->port) + "/?token=" + impl_->opt.token;
}

void EditorServer::run() { impl_->http.listen_after_bind(); }
void EditorServer::stop() { impl_->stop(); }

}  // namespace hv
