// ${name} substitution over job files, TOML-aware (jobs/src/substitute.h).
#include "jobs/src/substitute.h"

#include <vector>

#include "store/base/did_you_mean.h"
#include "store/base/toml_text.h"

namespace hv {
namespace {

// A basic string's escaping of one value (TOML 1.0, "Basic strings").
std::string escape_basic(const std::string& v) {
  std::string o;
  for (unsigned char c : v) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      case '\r':
        o += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char b[8];
          std::snprintf(b, sizeof(b), "\\u%04x", c);
          o += b;
        } else {
          o += static_cast<char>(c);
        }
    }
  }
  return o;
}

std::string unknown(const std::string& name, const std::map<std::string, std::string>& vars) {
  std::vector<std::string> known;
  for (const auto& [k, v] : vars) known.push_back(k);
  const std::string best = closest_name(name, known);
  return "unknown variable '${" + name + "}'" +
         (best.empty() ? "" : " (did you mean '" + best + "'?)") + "; set it with --set " + name +
         "=VALUE or in [vars]";
}

Status expand_one(const std::string& where, const std::string& name,
                  std::map<std::string, std::string>* vars, std::map<std::string, int>* state,
                  std::vector<std::string>* stack) {
  int& st = (*state)[name];
  if (st == 2) return Status::ok();
  if (st == 1) {
    std::string chain;
    bool on = false;
    for (const std::string& s : *stack) {
      if (s == name) on = true;
      if (on) chain += s + " -> ";
    }
    return Status::invalid_argument(where + ": variable '" + name + "' refers to itself (" + chain +
                                    name + ")");
  }
  st = 1;
  stack->push_back(name);
  const std::string value = vars->at(name);
  std::string out;
  for (size_t i = 0; i < value.size();) {
    if (value.compare(i, 2, "${") == 0) {
      const size_t close = value.find('}', i + 2);
      const std::string ref = close == std::string::npos ? "" : value.substr(i + 2, close - i - 2);
      if (close == std::string::npos || !vars->count(ref)) {
        return Status::invalid_argument(where + ": [vars] " + name + ": " + unknown(ref, *vars));
      }
      HV_RETURN_IF_ERROR(expand_one(where, ref, vars, state, stack));
      out += vars->at(ref);
      if (out.size() > kMaxExpandedJobBytes) {
        return Status::invalid_argument(where + ": variable '" + name + "' expands to more than " +
                                        std::to_string(kMaxExpandedJobBytes >> 20) + " MiB");
      }
      i = close + 1;
      continue;
    }
    out += value[i++];
  }
  (*vars)[name] = std::move(out);
  stack->pop_back();
  (*state)[name] = 2;
  return Status::ok();
}

}  // namespace

Status expand_vars(const std::string& where, std::map<std::string, std::string>* vars) {
  std::map<std::string, int> state;
  std::vector<std::string> stack;
  std::vector<std::string> names;
  for (const auto& [k, v] : *vars) names.push_back(k);
  for (const std::string& n : names) HV_RETURN_IF_ERROR(expand_one(where, n, vars, &state, &stack));
  return Status::ok();
}

Status substitute_vars(const std::string& file, const std::string& text,
                       const std::map<std::string, std::string>& vars, std::string* out,
                       std::set<std::string>* used) {
  using In = TomlContext;
  In in = In::kValue;
  out->clear();
  TextPos pos;
  auto at = [&] { return pos.at(file); };
  for (size_t i = 0; i < text.size();) {
    if (in != In::kComment && text.compare(i, 2, "${") == 0) {
      const size_t close = text.find_first_of("}\n", i + 2);
      const std::string name =
          close == std::string::npos || text[close] != '}' ? "" : text.substr(i + 2, close - i - 2);
      auto it = vars.find(name);
      if (name.empty() || it == vars.end())
        return Status::invalid_argument(at() + ": " + unknown(name, vars));
      used->insert(name);
      const std::string& v = it->second;
      if (in == In::kBasic || in == In::kMlBasic) {
        *out += escape_basic(v);
      } else if (in == In::kLiteral || in == In::kMlLiteral) {
        if (v.find('\'') != std::string::npos ||
            (in == In::kLiteral && v.find('\n') != std::string::npos)) {
          return Status::invalid_argument(
              at() + ": the value of '${" + name +
              "}' cannot stand in a literal ('...') string; use a \"...\" string");
        }
        *out += v;
      } else {
        *out += v;  // a plain value: a number, an array, true / false
      }
      if (out->size() > kMaxExpandedJobBytes) {
        return Status::invalid_argument(at() + ": the job expands to more than " +
                                        std::to_string(kMaxExpandedJobBytes >> 20) +
                                        " MiB of text");
      }
      pos.col += static_cast<int>(close + 1 - i);
      i = close + 1;
      continue;
    }
    const size_t step = toml_step(text, i, &in);
    for (size_t k = 0; k < step && i < text.size(); ++k, ++i) {
      pos.advance(text[i]);
      *out += text[i];
    }
  }
  return Status::ok();
}

std::string vars_table_text(const std::string& text) {
  std::string out;
  bool in_vars = false;
  for (size_t a = 0; a < text.size();) {
    size_t b = text.find('\n', a);
    if (b == std::string::npos) b = text.size();
    const std::string line = text.substr(a, b - a);
    const size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] == '[') {
      const size_t close = line.find(']', first);
      std::string name =
          close == std::string::npos ? "" : line.substr(first + 1, close - first - 1);
      const size_t s = name.find_first_not_of(" \t"), e = name.find_last_not_of(" \t");
      name = s == std::string::npos ? "" : name.substr(s, e - s + 1);
      in_vars = name == "vars";
    }
    if (in_vars) out += line;
    if (b < text.size()) out += '\n';
    a = b + 1;
  }
  return out;
}

}  // namespace hv
