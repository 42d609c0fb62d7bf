#pragma once
// A job operator's options bound to the fields of the ops/ or render/ options struct they
// set. The default `hv ops` and docs/format/operators.md show is the struct's own
// default, so each default is written once; read() fills a struct from a parsed step.

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "jobs/job.h"

namespace hv {

// The shortest decimal text that reads back as `v` ("0.35", "10", "1e-05"), without an
// exponent unless the number is tiny or huge.
inline std::string shortest_number_text(double v) {
  char b[32];
  const bool plain = v == 0 || (std::fabs(v) >= 1e-4 && std::fabs(v) < 1e15);
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(b, sizeof(b), "%.*g", precision, v);
    if (std::strtod(b, nullptr) == v && (!plain || !std::strchr(b, 'e'))) break;
  }
  return b;
}

template <class Opts>
class OptionBinding {
 public:
  OptionBinding& number(const std::string& name, double Opts::*field, const std::string& help) {
    return add({name, OptionType::kDouble, shortest_number_text(Opts{}.*field), help},
               [=](const JobStep& s, Opts* o) { o->*field = s.number(name); });
  }
  OptionBinding& integer(const std::string& name, int Opts::*field, const std::string& help) {
    return add({name, OptionType::kInt, std::to_string(Opts{}.*field), help},
               [=](const JobStep& s, Opts* o) { o->*field = static_cast<int>(s.integer(name)); });
  }
  OptionBinding& flag(const std::string& name, bool Opts::*field, const std::string& help) {
    return add({name, OptionType::kBool, Opts{}.*field ? "true" : "false", help},
               [=](const JobStep& s, Opts* o) { o->*field = s.flag(name); });
  }
  // A point or direction, [x, y, z].
  OptionBinding& vec3(const std::string& name, Eigen::Vector3d Opts::*field,
                      const std::string& help) {
    const Eigen::Vector3d d = Opts{}.*field;
    OptionSpec spec{name, OptionType::kVector,
                    "[" + shortest_number_text(d[0]) + ", " + shortest_number_text(d[1]) + ", " +
                        shortest_number_text(d[2]) + "]",
                    help};
    spec.vector_size = 3;
    return add(spec, [=](const JobStep& s, Opts* o) {
      const std::vector<double>& v = s.vec(name);
      o->*field = Eigen::Vector3d(v[0], v[1], v[2]);
    });
  }
  // One of a few named values (the parser refuses any other name, suggesting the nearest).
  template <class E>
  OptionBinding& choice(const std::string& name, E Opts::*field,
                        const std::vector<std::pair<std::string, E>>& names,
                        const std::string& help) {
    OptionSpec spec{name, OptionType::kString, "", help};
    for (const auto& [n, e] : names) {
      spec.choices.push_back(n);
      if (spec.default_text.empty() && e == Opts{}.*field) spec.default_text = n;
    }
    return add(spec, [=](const JobStep& s, Opts* o) {
      for (const auto& [n, e] : names) {
        if (n == s.text(name)) o->*field = e;
      }
    });
  }

  // The bound options' specs, in declaration order.
  const std::vector<OptionSpec>& specs() const { return specs_; }
  // A struct with its defaults, then every bound option of `step` (set or defaulted).
  Opts read(const JobStep& step) const {
    Opts o;
    for (const auto& set : setters_) set(step, &o);
    return o;
  }

 private:
  OptionBinding& add(OptionSpec spec, std::function<void(const JobStep&, Opts*)> set) {
    specs_.push_back(std::move(spec));
    setters_.push_back(std::move(set));
    return *this;
  }
  std::vector<OptionSpec> specs_;
  std::vector<std::function<void(const JobStep&, Opts*)>> setters_;
};

}  // namespace hv
