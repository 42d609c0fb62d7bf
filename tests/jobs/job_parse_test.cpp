// Job files: every user error names file:line:col, misspelt keys are errors, variables.
#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "jobs/job.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

const char* kJob = R"([vars]
out = "renders"

[job]
store = "${store}"
frames = [0, 9]

[[step]]
op = "ops.slice"
kind = "time"
in = -1
out = 1

[[step]]
op = "render.splat"
camera = "orbit"
output = "${out}/frame-{frame:04}"
fov = 50
)";

class JobParseTest : public ::testing::Test {
 protected:
  Status parse(const std::string& text, Job* job,
               std::map<std::string, std::string> vars = {{"store", "/s"}}) {
    test::write_text(path_, text);
    return parse_job(path_, vars, job);
  }
  void expect_error(const std::string& from, const std::string& to,
                    const std::vector<std::string>& needles) {
    std::string t = kJob;
    const size_t p = t.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    t.replace(p, from.size(), to);
    Job job;
    Status s = parse(t, &job);
    ASSERT_FALSE(s.is_ok()) << "accepted: " << to;
    for (const std::string& n : needles)
      EXPECT_NE(s.message().find(n), std::string::npos) << "'" << n << "' not in " << s.message();
  }
  test::ScratchDir dir_{"jobparse"};
  const std::string path_ = dir_ / "job.toml";
};

TEST_F(JobParseTest, ValidJobHasDefaultsAndVariables) {
  Job job;
  Status s = parse(kJob, &job, {{"store", "/data/s"}, {"out", "/tmp/o"}});
  ASSERT_TRUE(s.is_ok()) << s.to_string();
  EXPECT_EQ(job.store, "/data/s");
  EXPECT_EQ(job.first_frame, 0);
  EXPECT_EQ(job.last_frame, 9);
  ASSERT_EQ(job.steps.size(), 2u);
  EXPECT_EQ(job.steps[0].integer("in"), -1);
  EXPECT_EQ(job.steps[1].text("output"), "/tmp/o/frame-{frame:04}") << "--set overrides [vars]";
  EXPECT_EQ(job.steps[1].number("fov"), 50.0);
  EXPECT_EQ(job.steps[1].number("splat_scale"), 0.35) << "declared default";
  EXPECT_TRUE(job.steps[1].flag("png"));
  EXPECT_EQ(job.steps[1].vec("orbit_degrees"), (std::vector<double>{-60, 60}));
  Job defaults;
  ASSERT_TRUE(parse(kJob, &defaults).is_ok());
  EXPECT_EQ(defaults.steps[1].text("output"), "renders/frame-{frame:04}") << "[vars] default";
}

TEST_F(JobParseTest, UnknownOperatorIsNamedWithItsPosition) {
  expect_error("op = \"render.splat\"", "op = \"render.splot\"",
               {"job.toml:15:6", "unknown operator 'render.splot'", "did you mean 'render.splat'"});
}

TEST_F(JobParseTest, MisspeltOptionIsAnError) {
  expect_error("fov = 50", "fvo = 50",
               {"job.toml:18:1", "unknown option 'fvo'", "did you mean 'fov'"});
  expect_error("[job]", "[jbo]", {"job.toml:4:", "unknown table 'jbo'"});
  expect_error("frames = [0, 9]", "frame = [0, 9]",
               {"job.toml:6:1", "unknown key 'job.frame'", "did you mean 'frames'"});
}

TEST_F(JobParseTest, WrongTypesAndMissingOptionsAreNamed) {
  expect_error("fov = 50", "fov = \"wide\"", {"job.toml:18:7", "option 'fov' must be a number"});
  expect_error("in = -1", "in = 0.5", {"job.toml:11:6", "option 'in' must be an integer"});
  expect_error("output = \"${out}/frame-{frame:04}\"\n", "",
               {"job.toml:14:", "needs option 'output'"});
  expect_error("kind = \"time\"", "kind = \"diagonal\"",
               {"job.toml:10:8", "must be time, hyperplane or line"});
  expect_error("in = -1\nout = 1", "in = 1\nout = -1", {"job.toml:12:", "out must be >= in"});
}

// The splat kernel's keys are range-checked where they are written.
TEST_F(JobParseTest, SplatKernelKeysOutOfRangeAreNamed) {
  expect_error("fov = 50", "fov = 50\ncutoff = 0.5",
               {"job.toml:19:", "option 'cutoff'", "must be 1 to 4 standard deviations"});
  expect_error("fov = 50", "fov = 50\ncolour_power = 0",
               {"job.toml:19:", "option 'colour_power'", "must be 1 to 4"});
  expect_error("fov = 50", "fov = 50\nview_power = 9",
               {"job.toml:19:", "option 'view_power'", "must be 0 to 8"});
  expect_error("fov = 50", "fov = 50\nview_power = -1",
               {"job.toml:19:", "option 'view_power'", "must be 0 to 8"});
  // Named values are checked by the parser, at the value, with the nearest name.
  expect_error(
      "fov = 50", "fov = 50\npng_compression = \"best\"",
      {"job.toml:19:19", "option 'png_compression' must be one of 'fast', 'small', not 'best'"});
  expect_error(
      "fov = 50", "fov = 50\nexr_compression = \"dwaa\"",
      {"job.toml:19:19",
       "option 'exr_compression' must be one of 'zip', 'zips', 'piz', 'rle', 'none', not 'dwaa'"});
  expect_error("fov = 50", "fov = 50\nexr_compression = \"zipp\"",
               {"job.toml:19:19", "did you mean 'zip'"});
  expect_error("fov = 50", "fov = 50\nlight = \"sun\"",
               {"job.toml:19:9",
                "option 'light' must be one of '', 'directional', 'spot', 'point', not 'sun'"});
  Job job;
  std::string ok = kJob;
  ok.replace(ok.find("fov = 50"), 8, "fov = 50\ncutoff = 3\ncolour_power = 1");
  ASSERT_TRUE(parse(ok, &job).is_ok());
  EXPECT_EQ(job.steps[1].number("cutoff"), 3.0);
  EXPECT_EQ(job.steps[1].number("colour_power"), 1.0);
}

// Strokes painted on views (ops.select.graphcut): each key checked where it is.
TEST_F(JobParseTest, StrokeTablesAreCheckedKeyByKey) {
  const std::string head =
      "[job]\nstore = \"${store}\"\n\n[[step]]\nop = \"ops.select.graphcut\"\nname = \"n\"\n"
      "roi = [0, 0, 0, 1, 1, 1]\nbackground = [0, 0, 0, 0]\n";
  auto fails = [&](const std::string& strokes, const std::vector<std::string>& needles) {
    Job job;
    Status s = parse(head + "object_strokes = " + strokes + "\n", &job);
    ASSERT_FALSE(s.is_ok()) << "accepted: " << strokes;
    for (const std::string& n : needles)
      EXPECT_NE(s.message().find(n), std::string::npos) << s.message();
  };
  fails("[{camera = \"cam0\", points = [1, 2], colour = 3}]",
        {"job.toml:9:",
         "unknown key 'colour' in step 1 (ops.select.graphcut) option 'object_strokes[0]'"});
  fails("[{camera = \"cam0\", view = 2, points = [1, 2]}]",
        {"option 'object_strokes[0]': needs camera", "not both"});
  fails("[{points = [1, 2]}]", {"option 'object_strokes[0]': needs camera"});
  fails("[{camera = \"cam0\", points = [1, 2, 3]}]",
        {"job.toml:9:", "option 'object_strokes[0]': points must be [x, y, x, y, ...]"});
  fails("[{camera = \"cam0\", points = [1, 2]}, {camera = \"cam0\"}]",
        {"option 'object_strokes[1]': needs points"});
  fails("[{view = 0, points = [1, 2]}]",
        {"option 'object_strokes[0]': view must be a step number"});
  fails("[{camera = \"cam0\", frame = -1, points = [1, 2]}]",
        {"option 'object_strokes[0]': frame must be a frame number"});
  fails("[[1, 2]]", {"option 'object_strokes[0]': must be a table"});
  fails("{camera = \"cam0\"}",
        {"option 'object_strokes' must be an array of {camera or view, frame, points} tables"});
  Job job;
  ASSERT_TRUE(parse(head + "object_strokes = [{camera = \"cam0\", frame = 3, points = [1, 2, 5.5, "
                           "6]}, {view = 4, "
                           "points = [7, 8]}]\n",
                    &job)
                  .is_ok());
  const auto& k = job.steps[0].at("object_strokes").strokes;
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[0].camera, "cam0");
  EXPECT_EQ(k[0].frame, 3);
  EXPECT_EQ(k[0].points, (std::vector<double>{1, 2, 5.5, 6}));
  EXPECT_EQ(k[1].view, 4);
  EXPECT_EQ(k[0].loc.line, 9);
}

TEST_F(JobParseTest, UnknownVariableAndMissingSliceAreNamed) {
  expect_error("\"${out}/frame", "\"${outdir}/frame",
               {"job.toml:17:11", "unknown variable '${outdir}'", "--set outdir="});
  expect_error("op = \"ops.slice\"\nkind = \"time\"\nin = -1\nout = 1",
               "op = \"export.points\"\noutput = \"x.ply\"",
               {"job.toml:8:", "no slice to work on"});
  Job job;
  EXPECT_TRUE(parse_job(dir_ / "missing.toml", {}, &job).is_not_found());
}

TEST_F(JobParseTest, VariablesAreTomlAware) {
  // In comments they are left alone; in basic strings their value is escaped; outside
  // strings they stand for numbers; [vars] may use other variables.
  const std::string text = R"(# a ${comment} is not a variable
[vars]
root = "/r"
out = "${root}/o"    # uses root

[job]
store = "${store}"
frames = [${first}, ${last}]

[[step]]
op = "ops.slice"

[[step]]
op = "export.points"
output = "${out}/${name}-{frame}.ply"
)";
  Job job;
  Status s =
      parse(text, &job,
            {{"store", "C:\\temp\\s"}, {"first", "2"}, {"last", "5"}, {"name", "say \"hi\""}});
  ASSERT_TRUE(s.is_ok()) << s.to_string();
  EXPECT_EQ(job.store, "C:\\temp\\s") << "a backslash stays a backslash";
  EXPECT_EQ(job.first_frame, 2);
  EXPECT_EQ(job.last_frame, 5);
  EXPECT_EQ(job.steps[1].text("output"), "/r/o/say \"hi\"-{frame}.ply");
}

TEST_F(JobParseTest, SelfReferringVariablesAreCyclesNotHangs) {
  Job job;
  Status s = parse("[vars]\nout = \"${out}${out}\"\n[job]\nstore = \"${out}\"\n", &job);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("variable 'out' refers to itself (out -> out)"), std::string::npos)
      << s.message();
  s = parse("[vars]\na = \"${b}\"\nb = \"x${a}\"\n[job]\nstore = \"${a}\"\n", &job);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("refers to itself (a -> b -> a)"), std::string::npos) << s.message();
  // Doubling ten times over 2,000 references: bounded, refused quickly.
  std::string vars = "[vars]\nv0 = \"" + std::string(1000, 'x') + "\"\n";
  for (int i = 1; i <= 10; ++i)
    vars += "v" + std::to_string(i) + " = \"${v" + std::to_string(i - 1) + "}${v" +
            std::to_string(i - 1) + "}\"\n";
  std::string refs;
  for (int i = 0; i < 2000; ++i) refs += "${v10}";
  const auto t0 = std::chrono::steady_clock::now();
  s = parse(vars + "[job]\nstore = \"" + refs + "\"\n", &job);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("expands to more than 16 MiB"), std::string::npos) << s.message();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

TEST_F(JobParseTest, NumbersOutOfRangeAndBadFrameFieldsAreNamed) {
  expect_error("fov = 50", "fov = nan", {"job.toml:18:7", "must be a finite number"});
  expect_error("in = -1", "in = -99999999999", {"job.toml:11:6", "between -1e9 and 1e9"});
  expect_error("frames = [0, 9]", "frames = [0, 99999999999]", {"job.toml:6:10", "<= 1e9"});
  expect_error("frame-{frame:04}", "frame-{frame:32}",
               {"job.toml:17:", "option 'output'", "bad frame field '{frame:32}'"});
  expect_error("frame-{frame:04}", "frame-{frame:2147483647}", {"bad frame field"});
  expect_error("fov = 50", "video = true\npng = false", {"option 'video'", "set png = true"});
}

TEST_F(JobParseTest, NonAsciiOutsideStringsAndBadUtf8AreErrorsBeforeToml) {
  // Debian's toml++ reaches __builtin_unreachable on some of these (hv_fuzz under UBSan).
  expect_error("fov = 50", "fov = 50 \xc3\xa9",
               {"job.toml:18:10", "non-ASCII character outside a string"});
  expect_error("fov = 50", "caf\xc3\xa9 = 50", {"job.toml:18:4", "non-ASCII"});
  expect_error("frame-{frame:04}", "frame-{frame:04}\xfb", {"job.toml:17:", "not valid UTF-8"});
  Job job;
  std::string t = kJob;
  t.replace(t.find("fov = 50"), 8, "fov = 50  # \xc3\xa9t\xc3\xa9");  // fine in a comment
  EXPECT_TRUE(parse(t, &job).is_ok());
}

TEST_F(JobParseTest, RegistryListsEveryOperatorWithHelp) {
  for (const char* name : {"ops.slice", "render.splat", "export.points"}) {
    const OperatorSpec* op = find_operator(name);
    ASSERT_NE(op, nullptr) << name;
    EXPECT_FALSE(op->help.empty());
    for (const OptionSpec& o : op->options) EXPECT_FALSE(o.help.empty()) << name << "." << o.name;
  }
}

// hv ops --json: every operator of the registry, machine-readable.
TEST_F(JobParseTest, OpsJsonListsEveryOperatorWithItsOptions) {
  const test::RunResult r = test::run_hv("ops --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j.size(), operator_registry().size());
  for (size_t i = 0; i < j.size(); ++i) {
    const OperatorSpec& op = operator_registry()[i];
    EXPECT_EQ(j[i].at("name"), op.name);
    ASSERT_EQ(j[i].at("options").size(), op.options.size()) << op.name;
    for (size_t k = 0; k < op.options.size(); ++k) {
      EXPECT_EQ(j[i]["options"][k].at("name"), op.options[k].name);
      EXPECT_EQ(j[i]["options"][k].at("default"), op.options[k].default_text);
      EXPECT_EQ(j[i]["options"][k].at("required"), op.options[k].required);
    }
  }
  EXPECT_NE(r.output.find("\"edit.transform\""), std::string::npos);
}

// docs/format/operators.md is generated from the registry and must not drift from it.
TEST_F(JobParseTest, OperatorDocsAreUpToDate) {
  const test::RunResult r = test::run_hv("ops --markdown");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.output, test::read_text(std::string(HV_SOURCE_DIR) + "/docs/format/operators.md"))
      << "regenerate with: build/hv ops --markdown > docs/format/operators.md";
}

// Every declared default of every operator parses as its option's type, and one that does
// not is an error naming the operator, the option and the text, not a silent zero.
TEST(OperatorDefaults, EveryDeclaredDefaultParses) {
  ASSERT_GT(operator_registry().size(), 10u);
  for (const OperatorSpec& op : operator_registry()) {
    const Status s = check_operator_defaults(op);
    EXPECT_TRUE(s.is_ok()) << s.to_string();
  }
}

TEST(OperatorDefaults, ABadDefaultFailsLoudly) {
  for (const auto& [type, text] :
       std::vector<std::pair<OptionType, std::string>>{{OptionType::kDouble, "0.3.5"},
                                                       {OptionType::kInt, "2.5"},
                                                       {OptionType::kBool, "yes"},
                                                       {OptionType::kVector, "[1, 2"},
                                                       {OptionType::kDouble, "\"0.5\""}}) {
    OperatorSpec op{"test.op", "", {OptionSpec{"radius", type, text, ""}}};
    const Status s = check_operator_defaults(op);
    ASSERT_FALSE(s.is_ok()) << text;
    EXPECT_NE(s.message().find("test.op"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find("'radius'"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(text), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace hv
