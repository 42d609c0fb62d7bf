// Job file parsing and validation (docs/format/job.md). Every user error names
// file:line:col (after pbrt-v4's FileLoc / ReportUnused).
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "ingest/capture.h"
#include "jobs/job.h"
#include "jobs/src/operator.h"
#include "jobs/src/substitute.h"
#include "store/base/did_you_mean.h"
#include "store/base/toml_text.h"

namespace hv {
namespace {

constexpr int64_t kMaxJobInt = 1000000000;  // frames, sizes, counts: keeps every sum in int

FileLoc loc_of(const std::string& file, const toml::source_region& r) {
  return FileLoc{file, static_cast<int>(r.begin.line), static_cast<int>(r.begin.column)};
}

std::string suggest(const std::string& key, const std::vector<std::string>& known) {
  const std::string best = closest_name(key, known);
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

Status error(const FileLoc& at, const std::string& msg) {
  return Status::invalid_argument(at.to_string() + ": " + msg);
}

Status parse_toml(const std::string& file, const std::string& text, toml::table* out) {
  HV_RETURN_IF_ERROR(check_toml_text(file, text));
  try {
    *out = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    return error(loc_of(file, e.source()), std::string(e.description()));
  }
  return Status::ok();
}

Status convert(const std::string& file, const OptionSpec& spec, const toml::node& n,
               const std::string& what, OptionValue* v) {
  const FileLoc at = loc_of(file, n.source());
  v->loc = at;
  v->set = true;
  auto bad = [&](const std::string& need) { return error(at, what + " must be " + need); };
  switch (spec.type) {
    case OptionType::kBool:
      if (auto b = n.value_exact<bool>()) {
        v->b = *b;
        return Status::ok();
      }
      return bad("true or false");
    case OptionType::kInt:
      if (auto i = n.value_exact<int64_t>()) {
        if (*i < -kMaxJobInt || *i > kMaxJobInt) return bad("an integer between -1e9 and 1e9");
        v->i = *i;
        v->d = static_cast<double>(*i);
        return Status::ok();
      }
      return bad("an integer");
    case OptionType::kDouble:
      if (auto d = n.value<double>()) {
        if (!std::isfinite(*d)) return bad("a finite number");
        v->d = *d;
        return Status::ok();
      }
      return bad("a number");
    case OptionType::kString:
      if (auto s = n.value_exact<std::string>()) {
        if (!spec.choices.empty() &&
            std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end()) {
          std::string list;
          for (const std::string& c : spec.choices) list += (list.empty() ? "'" : ", '") + c + "'";
          return error(at, what + " must be one of " + list + ", not '" + *s + "'" +
                               suggest(*s, spec.choices));
        }
        v->s = *s;
        return Status::ok();
      }
      return bad("a string");
    case OptionType::kVector: {
      const toml::array* a = n.as_array();
      const std::string need = spec.vector_size
                                   ? "an array of " + std::to_string(spec.vector_size) + " numbers"
                                   : "an array of numbers";
      if (!a || (spec.vector_size && a->size() != spec.vector_size)) return bad(need);
      v->v.clear();
      for (const toml::node& e : *a) {
        auto d = e.value<double>();
        if (!d || !std::isfinite(*d)) return bad(need + " (finite)");
        v->v.push_back(*d);
      }
      return Status::ok();
    }
    case OptionType::kKeyframes: {
      const toml::array* a = n.as_array();
      if (!a) return bad("an array of {frame, position, look_at} tables");
      v->keys.clear();
      for (const toml::node& e : *a) {
        const toml::table* t = e.as_table();
        const FileLoc kat = loc_of(file, e.source());
        if (!t)
          return error(kat, what + ": each keyframe must be a table {frame, position, look_at}");
        JobKeyframe k;
        for (const auto& [key, val] : *t) {
          const std::string name(key.str());
          if (name == "frame") {
            auto f = val.value<double>();
            if (!f || !std::isfinite(*f))
              return error(loc_of(file, val.source()), what + ".frame must be a finite number");
            k.frame = *f;
          } else if (name == "position" || name == "look_at") {
            const toml::array* p = val.as_array();
            std::vector<double>& dst = name == "position" ? k.position : k.look_at;
            if (!p || p->size() != 3)
              return error(loc_of(file, val.source()), what + "." + name + " must be [x, y, z]");
            for (const toml::node& c : *p) {
              auto d = c.value<double>();
              if (!d || !std::isfinite(*d))
                return error(loc_of(file, c.source()), what + "." + name + " must be [x, y, z]");
              dst.push_back(*d);
            }
          } else {
            return error(loc_of(file, key.source()),
                         "unknown key '" + name + "' in a keyframe" +
                             suggest(name, {"frame", "position", "look_at"}));
          }
        }
        if (k.position.empty() || k.look_at.empty())
          return error(kat, what + ": a keyframe needs position and look_at");
        v->keys.push_back(k);
      }
      std::sort(v->keys.begin(), v->keys.end(),
                [](const auto& a, const auto& b) { return a.frame < b.frame; });
      return Status::ok();
    }
    case OptionType::kStrokes: {
      const toml::array* a = n.as_array();
      if (!a) return bad("an array of {camera or view, frame, points} tables");
      v->strokes.clear();
      for (const toml::node& e : *a) {
        const toml::table* t = e.as_table();
        JobStroke k;
        k.loc = loc_of(file, e.source());
        // "... option 'object_strokes'" -> "... option 'object_strokes[2]'"
        std::string item = what;
        item.insert(item.size() - (item.back() == '\'' ? 1 : 0),
                    "[" + std::to_string(v->strokes.size()) + "]");
        if (!t) return error(k.loc, item + ": must be a table {camera or view, frame, points}");
        for (const auto& [key, val] : *t) {
          const std::string name(key.str());
          const FileLoc vat = loc_of(file, val.source());
          if (name == "camera") {
            auto c = val.value_exact<std::string>();
            if (!c) return error(vat, item + ": camera must be a string (a capture camera's name)");
            k.camera = *c;
          } else if (name == "view" || name == "frame") {
            auto i = val.value_exact<int64_t>();
            if (!i || *i < (name == "view" ? 1 : 0) || *i > kMaxJobInt) {
              return error(vat, item + ": " + name +
                                    (name == "view" ? " must be a step number (1, 2, ...)"
                                                    : " must be a frame number (>= 0)"));
            }
            (name == "view" ? k.view : k.frame) = *i;
          } else if (name == "points") {
            const toml::array* p = val.as_array();
            if (!p || p->empty() || p->size() % 2 != 0) {
              return error(vat, item + ": points must be [x, y, x, y, ...] in pixels");
            }
            for (const toml::node& c : *p) {
              auto d = c.value<double>();
              if (!d || !std::isfinite(*d))
                return error(loc_of(file, c.source()), item + ": points must be numbers");
              k.points.push_back(*d);
            }
          } else {
            return error(loc_of(file, key.source()),
                         "unknown key '" + name + "' in " + item +
                             suggest(name, {"camera", "view", "frame", "points"}));
          }
        }
        if (k.camera.empty() == (k.view == 0)) {
          return error(
              k.loc,
              item +
                  ": needs camera = \"<capture camera>\" or view = <render step number>, not both");
        }
        if (k.points.empty()) return error(k.loc, item + ": needs points = [x, y, ...]");
        v->strokes.push_back(std::move(k));
      }
      return Status::ok();
    }
  }
  return Status::ok();
}

// Parses a declared default (it is TOML too); a default that does not parse is the
// operator's bug, reported as one rather than read as zero.
Status default_value(const std::string& op, const OptionSpec& spec, OptionValue* v) {
  *v = OptionValue();
  v->type = spec.type;
  if (spec.default_text.empty()) return Status::ok();
  const std::string text =
      "v = " +
      (spec.type == OptionType::kString ? "\"" + spec.default_text + "\"" : spec.default_text);
  Status s;
  try {
    toml::table t = toml::parse(text);
    s = convert("<default>", spec, *t.get("v"), spec.name, v);
  } catch (const toml::parse_error& e) {
    s = Status::invalid_argument(std::string(e.description()));
  }
  v->set = false;
  return s.with_context(op + "'s declared default for '" + spec.name + "' (" + spec.default_text +
                        ")");
}

}  // namespace

Status check_operator_defaults(const OperatorSpec& spec) {
  for (const OptionSpec& o : spec.options) {
    OptionValue v;
    HV_RETURN_IF_ERROR(default_value(spec.name, o, &v));
  }
  return Status::ok();
}

std::string FileLoc::to_string() const {
  if (line == 0) return file;  // a command-line option, e.g. --frames
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

double JobStep::number(const std::string& name) const {
  const OptionValue& v = at(name);
  return v.type == OptionType::kInt ? static_cast<double>(v.i) : v.d;
}

std::string JobStep::where(const std::string& option) const {
  auto it = options.find(option);
  const FileLoc& l = (it != options.end() && it->second.set) ? it->second.loc : loc;
  return l.to_string() + ": step " + std::to_string(index + 1) + " (" + op + ") option '" + option +
         "'";
}

Status parse_job(const std::string& file, const std::map<std::string, std::string>& cli_vars,
                 Job* out) {
  std::stringstream ss;
  if (file == "-") {  // a job piped in: named <stdin> in messages
    ss << std::cin.rdbuf();
  } else {
    std::ifstream f(file, std::ios::binary);
    if (!f) return Status::not_found(file + ": cannot open job file");
    ss << f.rdbuf();
  }
  return parse_job_text(file == "-" ? "<stdin>" : file, ss.str(), cli_vars, out);
}

Status parse_job_text(const std::string& path, const std::string& raw,
                      const std::map<std::string, std::string>& cli_vars, Job* out) {
  // Pass 1: the [vars] table alone (its values may use other variables), then the whole
  // text with every variable substituted, TOML-aware (jobs/src/substitute.h).
  std::map<std::string, std::string> vars;
  std::set<std::string> used;  // referenced in the text or by another variable
  std::string vars_at = path + ":1:1";
  {
    toml::table t;
    HV_RETURN_IF_ERROR(parse_toml(path, vars_table_text(raw), &t));
    if (const toml::table* vt = t["vars"].as_table()) {
      vars_at = loc_of(path, vt->source()).to_string();
      for (const auto& [k, v] : *vt) {
        auto s = v.value_exact<std::string>();
        if (!s) return error(loc_of(path, v.source()), "[vars] values must be strings");
        vars[std::string(k.str())] = *s;
        for (size_t p = s->find("${"); p != std::string::npos; p = s->find("${", p + 2)) {
          const size_t e = s->find('}', p);
          if (e != std::string::npos) used.insert(s->substr(p + 2, e - p - 2));
        }
      }
    }
  }
  std::set<std::string> declared;
  for (const auto& [k, v] : vars) declared.insert(k);
  for (const auto& [k, v] : cli_vars) vars[k] = v;  // --set values are taken literally
  std::map<std::string, std::string> expanded = vars;
  HV_RETURN_IF_ERROR(expand_vars(vars_at, &expanded));
  Job job;
  job.path = path;
  HV_RETURN_IF_ERROR(substitute_vars(path, raw, expanded, &job.text, &used));
  for (const auto& [k, v] : cli_vars) {
    if (declared.count(k) || used.count(k)) continue;
    std::vector<std::string> known(declared.begin(), declared.end());
    known.insert(known.end(), used.begin(), used.end());
    return Status::invalid_argument("--set " + k + ": " + path + " has no variable '" + k + "'" +
                                    suggest(k, known) + (known.empty() ? " (it uses none)" : ""));
  }
  toml::table root;
  HV_RETURN_IF_ERROR(parse_toml(path, job.text, &root));

  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key != "job" && key != "vars" && key != "step") {
      return error(loc_of(path, k.source()),
                   "unknown table '" + key + "'" + suggest(key, {"job", "vars", "step"}));
    }
  }
  const toml::table* jt = root["job"].as_table();
  if (!jt) return error(FileLoc{path, 1, 1}, "missing [job] table (with store = \"...\")");
  for (const auto& [k, v] : *jt) {
    const std::string key(k.str());
    const FileLoc at = loc_of(path, v.source());
    if (key == "store" || key == "capture") {
      auto s = v.value_exact<std::string>();
      if (!s) return error(at, "job." + key + " must be a string");
      (key == "store" ? job.store : job.capture) = *s;
    } else if (key == "frames") {
      const toml::array* a = v.as_array();
      auto fa = a && a->size() == 2 ? (*a)[0].value_exact<int64_t>() : std::optional<int64_t>();
      auto fb = a && a->size() == 2 ? (*a)[1].value_exact<int64_t>() : std::optional<int64_t>();
      if (!fa || !fb || *fa < 0 || *fb < *fa || *fb > kMaxJobInt) {
        return error(at,
                     "job.frames must be [first, last] integers with 0 <= first <= last <= 1e9");
      }
      job.first_frame = static_cast<int>(*fa);
      job.last_frame = static_cast<int>(*fb);
      job.frames_loc = at;
    } else {
      return error(loc_of(path, k.source()),
                   "unknown key 'job." + key + "'" + suggest(key, {"store", "capture", "frames"}));
    }
  }
  if (job.store.empty()) return error(loc_of(path, jt->source()), "job.store is required");

  const toml::array* steps = root["step"].as_array();
  if (!steps || steps->empty())
    return error(FileLoc{path, 1, 1}, "no [[step]] tables: a job needs at least one step");
  bool have_slice = false;
  for (const toml::node& sn : *steps) {
    const toml::table* st = sn.as_table();
    JobStep step;
    step.index = static_cast<int>(job.steps.size());
    step.loc = loc_of(path, sn.source());
    if (!st) return error(step.loc, "each [[step]] must be a table");
    const toml::node* opn = st->get("op");
    auto opname = opn ? opn->value_exact<std::string>() : std::optional<std::string>();
    if (!opname)
      return error(step.loc,
                   "step " + std::to_string(step.index + 1) + " needs op = \"<operator>\"");
    const OperatorSpec* spec = find_operator(*opname);
    if (!spec) {
      std::vector<std::string> names;
      for (const OperatorSpec& o : operator_registry()) names.push_back(o.name);
      return error(
          loc_of(path, opn->source()),
          "unknown operator '" + *opname + "'" + suggest(*opname, names) + " (hv ops lists them)");
    }
    step.op = spec->name;
    for (const OptionSpec& o : spec->options)
      HV_RETURN_IF_ERROR(default_value(spec->name, o, &step.options[o.name]));
    std::vector<std::string> names;
    for (const OptionSpec& o : spec->options) names.push_back(o.name);
    for (const auto& [k, v] : *st) {
      const std::string key(k.str());
      if (key == "op") continue;
      auto it = std::find_if(spec->options.begin(), spec->options.end(),
                             [&](const OptionSpec& o) { return o.name == key; });
      if (it == spec->options.end()) {
        return error(loc_of(path, k.source()), "step " + std::to_string(step.index + 1) + " (" +
                                                   step.op + "): unknown option '" + key + "'" +
                                                   suggest(key, names));
      }
      HV_RETURN_IF_ERROR(convert(
          path, *it, v,
          "step " + std::to_string(step.index + 1) + " (" + step.op + ") option '" + key + "'",
          &step.options[key]));
    }
    for (const OptionSpec& o : spec->options) {
      if (o.required && !step.options[o.name].set) {
        return error(step.loc, "step " + std::to_string(step.index + 1) + " (" + step.op +
                                   ") needs option '" + o.name + "'");
      }
    }
    for (const OptionSpec& o : spec->options) {
      if (o.frame_pattern && step.options.count(o.name))
        HV_RETURN_IF_ERROR(check_frame_pattern(step.text(o.name), step.where(o.name)));
    }
    // Step-level semantics that need no store; a per-frame step works on a slice.
    const Operator* op = find_operator_impl(step.op);
    if (op->phase() == OperatorPhase::kSlice) have_slice = true;
    if (op->phase() == OperatorPhase::kPerFrame && !have_slice) {
      return error(step.loc, "step " + std::to_string(step.index + 1) + " (" + step.op +
                                 ") has no slice to work on: put an ops.slice step before it");
    }
    HV_RETURN_IF_ERROR(op->check_step(step));
    job.steps.push_back(std::move(step));
  }
  *out = std::move(job);
  return Status::ok();
}

}  // namespace hv
