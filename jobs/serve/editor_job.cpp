// The job hv serve builds (jobs/serve/editor_job.h).
#include "jobs/serve/editor_job.h"

#include <toml++/toml.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "jobs/job.h"
#include "store/env.h"

namespace hv {

using json = nlohmann::json;

void to_json(json& j, const ViewSpec& v) {
  j = json{{"camera", v.camera},
           {"K", v.K},
           {"world_to_camera", v.world_to_camera},
           {"width", v.width},
           {"height", v.height}};
}
void from_json(const json& j, ViewSpec& v) {
  v.camera = j.at("camera").get<std::string>();
  v.K = j.at("K").get<std::vector<double>>();
  v.world_to_camera = j.at("world_to_camera").get<std::vector<double>>();
  v.width = j.at("width").get<int>();
  v.height = j.at("height").get<int>();
}

namespace {

bool bare_key(const std::string& k) {
  if (k.empty()) return false;
  for (char c : k) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

std::string toml_string(const std::string& s) {
  return json(s).dump(-1, ' ', false, json::error_handler_t::replace);  // JSON's escapes are TOML's
}

std::string toml_value(const json& v) {
  switch (v.type()) {
    case json::value_t::string:
      return toml_string(v.get<std::string>());
    case json::value_t::boolean:
      return v.get<bool>() ? "true" : "false";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return v.dump();
    case json::value_t::number_float: {
      std::string d = v.dump();  // shortest round-trip; TOML wants a point or an exponent
      if (d.find_first_of(".eE") == std::string::npos && d.find("inf") == std::string::npos &&
          d.find("nan") == std::string::npos) {
        d += ".0";
      }
      return d;
    }
    case json::value_t::array: {
      std::string out = "[";
      for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + toml_value(v[i]);
      return out + "]";
    }
    case json::value_t::object: {
      std::string out = "{";
      bool first = true;
      for (const auto& [k, x] : v.items()) {
        out += (first ? "" : ", ") + (bare_key(k) ? k : toml_string(k)) + " = " + toml_value(x);
        first = false;
      }
      return out + "}";
    }
    default:
      return "\"\"";
  }
}

// toml++ node -> JSON (a loaded job's steps).
json json_of(const toml::node& n) {
  if (auto s = n.value_exact<std::string>()) return *s;
  if (auto b = n.value_exact<bool>()) return *b;
  if (auto i = n.value_exact<int64_t>()) return *i;
  if (auto d = n.value_exact<double>()) return *d;
  if (const toml::array* a = n.as_array()) {
    json out = json::array();
    for (const toml::node& x : *a) out.push_back(json_of(x));
    return out;
  }
  if (const toml::table* t = n.as_table()) {
    json out = json::object();
    for (const auto& [k, x] : *t) out[std::string(k.str())] = json_of(x);
    return out;
  }
  return nullptr;
}

bool same_view(const ViewSpec& a, const ViewSpec& b) {
  return a.camera == b.camera && a.K == b.K && a.world_to_camera == b.world_to_camera &&
         a.width == b.width && a.height == b.height;
}

// Replaces {"$view": k} placeholders by step numbers: view k is step `first_view + k`.
json number_views(const json& step, int first_view) {
  json out = step;
  if (!out.contains("options")) return out;
  json& options = out["options"];
  if (options.contains("view") && options["view"].is_object()) {
    options["view"] = first_view + options["view"].at("$view").get<int>();
  }
  for (auto& [name, value] : options.items()) {
    if (!value.is_array()) continue;
    for (json& stroke : value) {
      if (stroke.is_object() && stroke.contains("view") && stroke["view"].is_object()) {
        stroke["view"] = first_view + stroke["view"].at("$view").get<int>();
      }
    }
  }
  return out;
}

}  // namespace

Status view_from_json(const json& v, ViewSpec* out) {
  if (!v.is_object()) return Status::invalid_argument("'view' must be an object");
  for (const auto& [k, x] : v.items()) {
    if (k != "camera" && k != "K" && k != "world_to_camera" && k != "width" && k != "height") {
      return Status::invalid_argument("view: unknown key '" + k +
                                      "' (camera, K, world_to_camera, width, height)");
    }
  }
  try {
    if (v.contains("camera")) out->camera = v["camera"].get<std::string>();
    if (v.contains("K")) out->K = v["K"].get<std::vector<double>>();
    if (v.contains("world_to_camera"))
      out->world_to_camera = v["world_to_camera"].get<std::vector<double>>();
    out->width = v.value("width", 0);
    out->height = v.value("height", 0);
  } catch (const json::exception& e) {
    return Status::invalid_argument(std::string("view: ") + e.what());
  }
  if (out->camera.empty() && (out->K.size() != 9 || out->world_to_camera.size() != 12)) {
    return Status::invalid_argument(
        "view: a camera name, or K (9 numbers) and world_to_camera (12 numbers)");
  }
  if (out->width < 0 || out->height < 0 || out->width > 8192 || out->height > 8192 ||
      (out->camera.empty() && (out->width == 0 || out->height == 0))) {
    return Status::invalid_argument(
        "view: width and height must be 1 to 8192 pixels (0: a capture camera's own)");
  }
  return Status::ok();
}

std::string step_toml(const json& step) {
  std::string out;
  if (step.contains("comment") && step["comment"].is_string()) {
    std::istringstream lines(step["comment"].get<std::string>());
    for (std::string l; std::getline(lines, l);) out += "# " + l + "\n";
  }
  out += "[[step]]\nop = " + toml_string(step.value("op", "")) + "\n";
  if (step.contains("options")) {
    for (const auto& [k, v] : step["options"].items())
      out += (bare_key(k) ? k : toml_string(k)) + " = " + toml_value(v) + "\n";
  }
  return out;
}

EditorJob::EditorJob(std::string store_path, std::string job_path, std::string views_dir)
    : store_path_(std::move(store_path)),
      job_path_(std::move(job_path)),
      views_dir_(std::move(views_dir)) {}

Status EditorJob::load(const std::string& job_path) {
  std::ifstream in(job_path, std::ios::binary);
  if (!in) return Status::not_found(job_path + ": cannot open job file");
  std::stringstream text;
  text << in.rdbuf();
  std::map<std::string, std::string> vars;  // a job of hv serve's names its store ${store}
  if (text.str().find("${store}") != std::string::npos) vars["store"] = store_path_;
  Job job;  // checked as hv run checks it (the store is checked by the caller)
  HV_RETURN_IF_ERROR(parse_job_text(job_path, text.str(), vars, &job));
  toml::table root;
  try {
    root = toml::parse(job.text, job_path);
  } catch (const toml::parse_error& e) {
    return Status::invalid_argument(job_path + ": " + std::string(e.description()));
  }
  loaded_.clear();
  if (const toml::array* steps = root["step"].as_array()) {
    for (const toml::node& n : *steps) {
      json step = json::object();
      json options = json::object();
      for (const auto& [k, v] : *n.as_table()) {
        if (k.str() == "op")
          step["op"] = json_of(v);
        else
          options[std::string(k.str())] = json_of(v);
      }
      step["options"] = options;
      loaded_.push_back(step);
    }
  }
  return Status::ok();
}

int EditorJob::view_number(const ViewSpec& view, std::vector<json>* added) const {
  int k = 0;
  for (const Action& a : actions_) {
    for (const json& v : a.views) {
      if (same_view(v.at("$spec").get<ViewSpec>(), view)) return k;
      ++k;
    }
  }
  for (const json& v : *added) {
    if (same_view(v.at("$spec").get<ViewSpec>(), view)) return k;
    ++k;
  }
  json step = json::object();
  step["$spec"] = view;
  added->push_back(step);
  return k;
}

Status EditorJob::prepare(const json& steps, const Capture* capture, std::string* apply_toml,
                          json* resolved) {
  if (!steps.is_array() || steps.empty())
    return Status::invalid_argument("'steps' must be a non-empty array");
  std::vector<json> added;  // views new with these steps
  json out = json::array();
  for (size_t i = 0; i < steps.size(); ++i) {
    const json& s = steps[i];
    const std::string at = "steps[" + std::to_string(i) + "]";
    if (!s.is_object())
      return Status::invalid_argument(at + ": must be an object {op, options, comment}");
    for (const auto& [k, v] : s.items()) {
      if (k != "op" && k != "options" && k != "comment") {
        return Status::invalid_argument(at + ": unknown key '" + k + "' (op, options, comment)");
      }
    }
    if (!s.contains("op") || !s["op"].is_string())
      return Status::invalid_argument(at + ".op: must be a string");
    if (s.contains("comment") && !s["comment"].is_string()) {
      return Status::invalid_argument(at + ".comment: must be a string");
    }
    if (s.contains("options") && !s["options"].is_object()) {
      return Status::invalid_argument(at + ".options: must be an object");
    }
    if (!operator_writes_store(s["op"].get<std::string>())) {
      return Status::invalid_argument(
          at + ".op: '" + s["op"].get<std::string>() +
          "' does not change the store (the page applies selection, edit and "
          "compositing steps; renders go in the render panel's job)");
    }
    json step = s;
    if (!step.contains("options")) step["options"] = json::object();
    // A view the page drew in, {camera} or {K, world_to_camera, width, height}: a capture
    // camera at its own size stays that camera; any other becomes a render step of the job
    // (numbered when the job is written) whose camera the points are in.
    auto resolve_view = [&](json* holder, const std::string& where) -> Status {
      ViewSpec v;
      const Status vs = view_from_json((*holder)["view"], &v);
      if (!vs.is_ok()) return Status::invalid_argument(where + ": " + vs.message());
      const Camera* cam = capture && !v.camera.empty() ? capture->camera(v.camera) : nullptr;
      if (!v.camera.empty() && !cam) {
        return Status::invalid_argument(where + ": no capture camera '" + v.camera + "'" +
                                        (capture ? " (" + capture->camera_names() + ")" : ""));
      }
      if (cam && (v.width == 0 || v.width == cam->width) &&
          (v.height == 0 || v.height == cam->height)) {
        holder->erase("view");  // the capture camera's own pixels
        (*holder)["camera"] = v.camera;
        return Status::ok();
      }
      (*holder)["view"] = json{{"$view", view_number(v, &added)}};
      return Status::ok();
    };
    json& options = step["options"];
    if (options.contains("view") && options["view"].is_object()) {  // ops.select drawn in a view
      HV_RETURN_IF_ERROR(resolve_view(&options, at + ".options.view"));
    }
    for (auto& [name, value] : options.items()) {
      if (!value.is_array()) continue;
      for (size_t j = 0; j < value.size(); ++j) {
        json& stroke = value[j];
        if (!stroke.is_object() || !stroke.contains("view") || !stroke["view"].is_object())
          continue;
        HV_RETURN_IF_ERROR(
            resolve_view(&stroke, at + ".options." + name + "[" + std::to_string(j) + "]"));
      }
    }
    out.push_back(step);
  }
  // The apply job: a time slice, every view so far, these steps.
  std::vector<json> views;
  for (const Action& a : actions_) views.insert(views.end(), a.views.begin(), a.views.end());
  views.insert(views.end(), added.begin(), added.end());
  std::string t = "[job]\nstore = " + toml_string(store_path_) + "\n\n";
  if (!views.empty()) t += "[[step]]\nop = \"ops.slice\"\n\n";
  for (size_t k = 0; k < views.size(); ++k) {
    t += view_step_toml(views[k].at("$spec").get<ViewSpec>(),
                        views_dir_ + "/view-" + std::to_string(k + 1) + "-{frame:04}") +
         "\n";
  }
  for (const json& s : out) t += step_toml(number_views(s, 2)) + "\n";
  *apply_toml = t;
  *resolved = json{{"steps", out}, {"views", added}};
  return Status::ok();
}

Status EditorJob::prepare_render(const json& s, std::string* run_toml, json* resolved) const {
  if (!s.is_object())
    return Status::invalid_argument("'step' must be an object {op, options, comment}");
  for (const auto& [k, v] : s.items()) {
    if (k != "op" && k != "options" && k != "comment") {
      return Status::invalid_argument("step: unknown key '" + k + "' (op, options, comment)");
    }
  }
  const std::string op = s.contains("op") && s["op"].is_string() ? s["op"].get<std::string>() : "";
  if (op != "render.splat" && op != "export.points") {
    return Status::invalid_argument(
        "step.op: the render panel runs render.splat or export.points, not '" + op + "'");
  }
  if (!s.contains("options") || !s["options"].is_object() || !s["options"].contains("output") ||
      !s["options"]["output"].is_string()) {
    return Status::invalid_argument(
        "step.options.output: must be a string (a path under the job's folder)");
  }
  const std::string out = s["options"]["output"].get<std::string>();
  const std::filesystem::path rel(out);
  bool up = false;
  for (const auto& part : rel) up = up || part == "..";
  if (out.empty() || rel.is_absolute() || up) {
    return Status::invalid_argument(
        "step.options.output: '" + out +
        "' must be a relative path inside the job's folder, without '..'");
  }
  json step = s;
  step["options"]["output"] =
      (std::filesystem::path(job_path_).parent_path() / rel).lexically_normal().string();
  *run_toml = "[job]\nstore = " + toml_string(store_path_) +
              "\n\n[[step]]\nop = \"ops.slice\"\n\n" + step_toml(step);
  *resolved = step;
  return Status::ok();
}

void EditorJob::commit(const json& resolved, uint64_t before, uint64_t after) {
  Action a;
  for (const json& s : resolved.at("steps")) a.steps.push_back(s);
  for (const json& v : resolved.at("views")) a.views.push_back(v);
  a.version_before = before;
  a.version_after = after;
  actions_.push_back(std::move(a));
  redo_.clear();
}

void EditorJob::undone() {
  redo_.push_back(std::move(actions_.back()));
  actions_.pop_back();
}

void EditorJob::redone() {
  actions_.push_back(std::move(redo_.back()));
  redo_.pop_back();
}

std::vector<json> EditorJob::all_steps() const {
  std::vector<json> steps = loaded_;
  std::vector<json> views;
  for (const Action& a : actions_) views.insert(views.end(), a.views.begin(), a.views.end());
  const int first_view =
      static_cast<int>(loaded_.size()) + 2;  // after the loaded steps and a slice
  if (!views.empty() || !renders_.empty()) {
    steps.push_back(json{{"op", "ops.slice"},
                         {"options", json::object()},
                         {"comment",
                          "A time slice: the views the strokes below were painted on, and the "
                          "renders at the end (hv serve)."}});
  }
  for (size_t k = 0; k < views.size(); ++k) {
    json v = views[k];
    v["$output"] = views_dir_ + "/view-" + std::to_string(k + 1) + "-{frame:04}";
    steps.push_back(v);
  }
  for (const Action& a : actions_) {
    for (const json& s : a.steps) steps.push_back(number_views(s, first_view));
  }
  steps.insert(steps.end(), renders_.begin(), renders_.end());
  return steps;
}

json EditorJob::steps_json() const {
  json out = json::array();
  for (const json& s : all_steps()) out.push_back(s);
  return out;
}

std::string EditorJob::toml() const {
  std::string t =
      "# Written by hv serve (docs/serve.md): every action of the editor is a step.\n"
      "# Replay on a copy of the store: hv run " +
      std::filesystem::path(job_path_).filename().string() +
      " --set store=COPY\n[vars]\nstore = " + toml_string(store_path_) +
      "\n\n[job]\nstore = \"${store}\"\n\n";
  for (const json& s : all_steps()) {
    if (s.contains("$spec")) {
      t += view_step_toml(s.at("$spec").get<ViewSpec>(), s.at("$output").get<std::string>()) + "\n";
    } else {
      t += step_toml(s) + "\n";
    }
  }
  return t;
}

Status EditorJob::save(Env* env) const {
  const std::string tmp = job_path_ + ".tmp";
  std::unique_ptr<WritableFile> f;
  HV_RETURN_IF_ERROR(env->new_writable_file(tmp, false, &f));
  HV_RETURN_IF_ERROR(f->append(toml()));
  HV_RETURN_IF_ERROR(f->sync());
  HV_RETURN_IF_ERROR(f->close());
  return env->rename_file(tmp, job_path_);
}

}  // namespace hv
