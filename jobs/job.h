#pragma once
// Job files: a list of steps, each naming a registered operator with its options
// (docs/format/job.md). parse_job() reads the TOML, substitutes ${variables}, checks
// every step against the operator registry (unknown operators, misspelt or mistyped
// options, missing required ones) and names file:line:col in every error, all before
// any tile is read. Plain values.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "store/base/status.h"

namespace hv {

struct FileLoc {
  std::string file;
  int line = 0, column = 0;
  std::string to_string() const;  // "file:line:col"
};

enum class OptionType { kBool, kInt, kDouble, kString, kVector, kKeyframes, kStrokes };

// A keyframe of a camera path in a job file.
struct JobKeyframe {
  double frame = 0;
  std::vector<double> position, look_at;
};

// A stroke painted on a view (selection tools): a polyline, or a marquee's corners, in
// pixels of a capture camera (`camera`) or of the camera a render step of the job uses
// (`view`, its 1-based step number) at `frame`.
struct JobStroke {
  std::string camera;
  int64_t view = 0;  // 0: none
  int64_t frame = 0;
  std::vector<double> points;  // x, y, x, y, ...
  FileLoc loc;
};

struct OptionValue {
  OptionType type = OptionType::kString;
  bool set = false;  // given in the job file (else the declared default)
  bool b = false;
  int64_t i = 0;
  double d = 0;
  std::string s;
  std::vector<double> v;
  std::vector<JobKeyframe> keys;
  std::vector<JobStroke> strokes;
  FileLoc loc;
};

struct OptionSpec {
  std::string name;
  OptionType type;
  std::string default_text;  // "" with required = true: must be given
  std::string help;
  bool required = false;
  size_t vector_size = 0;                 // kVector: exact length, 0 = any
  std::vector<std::string> choices = {};  // kString: the values it may take (empty: any)
  // kString: a path whose {frame} / {frame:04} fields expand per frame (an output), checked
  // as such when the job is read, and asked for a {frame} field where a step writes one per frame.
  bool frame_pattern = false;
};

struct OperatorSpec {
  std::string name;  // dotted: ops.slice, render.splat, export.points
  std::string help;
  std::vector<OptionSpec> options;
};

// The operators hv knows, with their options (jobs/operators/).
const std::vector<OperatorSpec>& operator_registry();
const OperatorSpec* find_operator(const std::string& name);
// Whether the operator changes the store (selections, edits, compositing): such steps run
// first, once, unsharded.
bool operator_writes_store(const std::string& name);
// Whether every declared default of `spec` parses as its option's type (a test runs it over
// the registry; a step of an operator whose default does not parse fails to load, loudly).
Status check_operator_defaults(const OperatorSpec& spec);
std::string option_type_name(OptionType t);
// The registry as JSON (hv ops --json; hv serve's option forms): name, help, whether it
// writes the store, and options (name, type, default, required, help; size and choices
// where declared).
std::string operators_json();

struct JobStep {
  std::string op;
  FileLoc loc;
  std::map<std::string, OptionValue> options;  // every declared option, defaults filled
  const OptionValue& at(const std::string& name) const { return options.at(name); }
  double number(const std::string& name) const;
  int64_t integer(const std::string& name) const { return at(name).i; }
  const std::string& text(const std::string& name) const { return at(name).s; }
  bool flag(const std::string& name) const { return at(name).b; }
  const std::vector<double>& vec(const std::string& name) const { return at(name).v; }
  // "file:line:col: step N (op) option 'name'" for messages.
  std::string where(const std::string& option) const;
  int index = 0;
};

struct Job {
  std::string path;
  std::string store;
  std::string capture;   // optional: cameras referred to by name
  int first_frame = -1;  // -1: the store's frames
  int last_frame = -1;
  FileLoc frames_loc;  // of job.frames, when given
  std::vector<JobStep> steps;
  std::string text;  // the job file after substitution (for fingerprints)
};

// vars: command-line variables (--set name=value); they override the file's [vars].
// `path` "-" reads the job from stdin (named "<stdin>" in messages).
Status parse_job(const std::string& path, const std::map<std::string, std::string>& vars, Job* out);
// The same for a job held in memory (a front end's), named `path` in messages.
Status parse_job_text(const std::string& path, const std::string& text,
                      const std::map<std::string, std::string>& vars, Job* out);

}  // namespace hv
