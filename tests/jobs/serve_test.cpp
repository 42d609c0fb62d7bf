// hv serve (jobs/serve/): the requests the editor page makes, against a served store on
// an ephemeral loopback port: views rendered by render.splat's own code (the bytes hv run
// writes), strokes painted on capture and virtual views, the graph cut, undo and redo,
// the saved job replayed by the job runner on a fresh store (bit-identical), and the
// refusals (no token, wrong Host or Origin, malformed or unknown input, a busy store).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <thread>

#include "jobs/job.h"
#include "jobs/runner.h"
#include "jobs/serve/preview.h"
#include "jobs/serve/server.h"
#include "nlohmann/json.hpp"
#include "tests/support/synth_store.h"

// Last: it brings <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace hv {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

const SynthOptions kSynth = test::synth_options(3, 160, 120, 2);

struct Served {
  std::unique_ptr<EditorServer> server;
  std::thread thread;
  int port = 0;
  std::string token = "0123456789abcdef0123456789abcdef";
  Served(const std::string& store, const std::string& job, size_t max_body = size_t{4} << 20,
         std::vector<std::string> allow_hosts = {}) {
    ServeOptions o;
    o.allow_hosts = std::move(allow_hosts);
    o.store = store;
    o.job = job;
    o.job_exists = fs::exists(job);
    o.token = token;
    o.mem_bytes = size_t{256} << 20;
    o.max_body_bytes = max_body;
    o.draft_samples = 20000;  // below a frame of the test store
    Status s = EditorServer::create(o, &server);
    if (!s.is_ok()) throw std::runtime_error(s.to_string());
    s = server->bind(&port);
    if (!s.is_ok()) throw std::runtime_error(s.to_string());
    thread = std::thread([this] { server->run(); });
  }
  ~Served() {
    server->stop();
    thread.join();
  }
  httplib::Headers headers() const { return {{"X-HV-Token", token}}; }
  httplib::Result post(const std::string& path, const json& body) {
    httplib::Client c("127.0.0.1", port);
    return c.Post(path.c_str(), headers(), body.dump(), "application/json");
  }
  json state() {
    httplib::Client c("127.0.0.1", port);
    auto r = c.Get("/api/state", headers());
    return json::parse(r->body);
  }
};

// Decodes a PNG (RGBA 8-bit).
std::vector<uint8_t> decode_png(const std::string& bytes, const std::string& dir, int* w, int* h) {
  const std::string f = dir + "/decode.png";
  test::write_text(f, bytes);
  auto in = OIIO::ImageInput::open(f);
  EXPECT_TRUE(in);
  if (!in) return {};
  *w = in->spec().width;
  *h = in->spec().height;
  std::vector<uint8_t> px(static_cast<size_t>(*w) * *h * 4, 255);
  EXPECT_TRUE(in->read_image(0, 0, 0, in->spec().nchannels == 4 ? 4 : 3, OIIO::TypeDesc::UINT8,
                             px.data(), 4));
  return px;
}

// Pixels of the figure (ground truth) in an object-id view.
std::vector<bool> figure_pixels(const std::vector<uint8_t>& ids, int w, int h) {
  uint8_t c[3];
  label_colour(kSynthFigure, c);
  std::vector<bool> m(static_cast<size_t>(w) * h);
  for (size_t i = 0; i < m.size(); ++i)
    m[i] = ids[4 * i] == c[0] && ids[4 * i + 1] == c[1] && ids[4 * i + 2] == c[2];
  return m;
}

// A job file written at `path` and parsed.
Job job_at(const std::string& path, const std::string& text) {
  test::write_text(path, text);
  Job job;
  const Status s = parse_job(path, {}, &job);
  EXPECT_TRUE(s.is_ok()) << s.to_string();
  return job;
}

double iou(const std::vector<bool>& a, const std::vector<bool>& b) {
  size_t i = 0, u = 0;
  for (size_t k = 0; k < a.size(); ++k) i += a[k] && b[k], u += a[k] || b[k];
  return u ? double(i) / u : 0;
}

// A virtual camera looking at `target` from `eye` (x right, y down, z forward), w x h.
json virtual_view(Eigen::Vector3d eye, Eigen::Vector3d target, int w, int h) {
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d(0, 1, 0)).normalized();
  const Eigen::Vector3d d = f.cross(r);
  const double fpx = (w / 2.0) / std::tan(30 * M_PI / 180);
  json Rt = json::array();
  for (const Eigen::Vector3d& row : {r, d, f}) {
    for (int k = 0; k < 3; ++k) Rt.push_back(row[k]);
    Rt.push_back(-row.dot(eye));
  }
  return json{{"K", {fpx, 0, (w - 1) / 2.0, 0, fpx, (h - 1) / 2.0, 0, 0, 1}},
              {"world_to_camera", Rt},
              {"width", w},
              {"height", h}};
}

// Strokes a user would paint on the figure in `view` (from the ground truth: the figure's
// box in that view): a ROI marquee around it, an object line down its middle and
// background lines beside it.
json strokes_on(const json& view, const std::vector<bool>& fig, int w, int h, json* roi,
                json* object, json* background) {
  int x0 = w, x1 = -1, y0 = h, y1 = -1;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (fig[y * w + x])
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  EXPECT_GT(x1, x0);
  const int mx = (x0 + x1) / 2, bw = x1 - x0, bh = y1 - y0;
  auto clampx = [&](int x) { return std::clamp(x, 0, w - 1); };
  auto clampy = [&](int y) { return std::clamp(y, 0, h - 1); };
  roi->push_back({{"view", view},
                  {"frame", 0},
                  {"points",
                   {clampx(x0 - bw * 3 / 5), clampy(y0 - bh / 6), clampx(x1 + bw * 3 / 5),
                    clampy(y1 + bh / 8)}}});
  // Object lines: the figure's pixels down three columns (a line each run of them).
  for (int x : {x0 + bw * 3 / 10, mx, x0 + bw * 7 / 10}) {
    json pts = json::array();
    for (int y = y0 + bh / 10; y <= y1 - bh / 10; y += 2) {
      if (fig[y * w + x]) {
        pts.push_back(x), pts.push_back(y);
      } else if (pts.size() >= 4) {
        object->push_back({{"view", view}, {"frame", 0}, {"points", pts}});
        pts = json::array();
      } else {
        pts = json::array();
      }
    }
    if (pts.size() >= 4) object->push_back({{"view", view}, {"frame", 0}, {"points", pts}});
  }
  // Background: a line each side of it, and one over the floor at its feet.
  const int left = clampx(x0 - bw / 4), right = clampx(x1 + bw / 4), floor = clampy(y1 + bh / 16);
  for (int x : {left, right})
    background->push_back({{"view", view}, {"frame", 0}, {"points", {x, clampy(y0), x, floor}}});
  background->push_back({{"view", view}, {"frame", 0}, {"points", {left, floor, right, floor}}});
  return json();
}

class ServeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { synth_ = new test::SynthStore(kSynth); }
  static void TearDownTestSuite() {
    delete synth_;
    synth_ = nullptr;
  }
  // A fresh copy of the synthetic store (each test edits its own).
  std::string fresh_store(const std::string& name) {
    const std::string to = dir_ / name;
    fs::copy(synth_->store, to, fs::copy_options::recursive);
    return to;
  }
  static test::SynthStore* synth_;
  test::ScratchDir dir_{"serve"};
};
test::SynthStore* ServeTest::synth_ = nullptr;

TEST_F(ServeTest, RefusesRequestsWithoutTheTokenOrFromAnotherHostOrOrigin) {
  const std::string store = fresh_store("s");
  Served sv(store, dir_ / "edit.toml", 64 << 10, {"studio-ws"});
  httplib::Client c("127.0.0.1", sv.port);
  EXPECT_EQ(c.Get("/api/state")->status, 403);
  EXPECT_EQ(c.Get("/api/state", {{"X-HV-Token", "0123456789abcdef0123456789abcdeX"}})->status, 403);
  EXPECT_EQ(c.Get("/?token=wrong")->status, 403);
  EXPECT_EQ(c.Get(("/?token=" + sv.token).c_str())->status, 200);
  auto wrong_host = c.Get("/api/state", {{"X-HV-Token", sv.token},
                                         {"Host", "attacker.example:" + std::to_string(sv.port)}});
  EXPECT_EQ(wrong_host->status, 403);
  EXPECT_NE(wrong_host->body.find("Host"), std::string::npos);
  // A name given with --allow-host is the served address too (and only with its port).
  EXPECT_EQ(c.Get("/api/state",
                  {{"X-HV-Token", sv.token}, {"Host", "studio-ws:" + std::to_string(sv.port)}})
                ->status,
            200);
  EXPECT_EQ(c.Get("/api/state", {{"X-HV-Token", sv.token}, {"Host", "studio-ws:1"}})->status, 403);
  auto wrong_origin =
      c.Post("/api/undo", {{"X-HV-Token", sv.token}, {"Origin", "http://attacker.example"}}, "{}",
             "application/json");
  EXPECT_EQ(wrong_origin->status, 403);
  // Only its own page: no file outside it, however the path is spelt.
  for (const char* p : {"/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd", "/store/MANIFEST",
                        "/editor.js/../../x"}) {
    auto r = c.Get((std::string(p) + "?token=" + sv.token).c_str());
    EXPECT_EQ(r->status, 404) << p;
  }
  // Bad bodies: one clear error each, nothing written.
  const uint64_t v0 = sv.state()["version"];
  auto r = sv.post("/api/apply", json::parse("{}"));
  EXPECT_EQ(r->status, 400);
  httplib::Client c2("127.0.0.1", sv.port);
  auto malformed = c2.Post("/api/apply", sv.headers(), "{\"steps\": [", "application/json");
  EXPECT_EQ(malformed->status, 400);
  EXPECT_NE(malformed->body.find("not JSON"), std::string::npos);
  auto unknown = sv.post("/api/apply", {{"steps", json::array()}, {"stpes", 1}});
  EXPECT_EQ(unknown->status, 400);
  EXPECT_NE(unknown->body.find("unknown key 'stpes'"), std::string::npos);
  auto bad_op = sv.post(
      "/api/apply", {{"steps", {{{"op", "ops.select.graphcutt"}, {"options", {{"name", "x"}}}}}}});
  EXPECT_EQ(bad_op->status, 400);
  auto bad_option = sv.post(
      "/api/apply",
      {{"steps", {{{"op", "edit.delete"}, {"options", {{"selection", "x"}, {"selecton", "y"}}}}}}});
  EXPECT_EQ(bad_option->status, 400);
  EXPECT_NE(bad_option->body.find("unknown option 'selecton'"), std::string::npos)
      << bad_option->body;
  auto no_selection = sv.post(
      "/api/apply", {{"steps", {{{"op", "edit.delete"}, {"options", {{"selection", "nope"}}}}}}});
  EXPECT_EQ(no_selection->status, 400) << no_selection->body;
  const json cam0 = {{"camera", "cam0"}};
  auto outside = sv.post(
      "/api/apply",
      {{"steps",
        {{{"op", "ops.select.graphcut"},
          {"options",
           {{"name", "x"},
            {"roi", {-9, -9, -9, 9, 9, 9}},
            {"object_strokes", {{{"view", cam0}, {"frame", 0}, {"points", {500, 10}}}}},
            {"background_strokes", {{{"view", cam0}, {"frame", 0}, {"points", {5, 10}}}}}}}}}}});
  EXPECT_EQ(outside->status, 400);
  EXPECT_NE(outside->body.find("object_strokes"), std::string::npos) << outside->body;
  EXPECT_EQ(sv.post("/api/view", {{"frame", 99}, {"view", cam0}})->status, 400);
  EXPECT_EQ(sv.post("/api/view", {{"frame", 0}, {"view", {{"camera", "cam7"}}}})->status, 400);
  EXPECT_EQ(sv.post("/api/view", {{"frame", 0}, {"view", cam0}, {"mode", "x-ray"}})->status, 400);
  EXPECT_EQ(sv.post("/api/undo", json::object())->status, 400);  // nothing to undo
  const std::string huge(100 << 10, ' ');
  auto big = c2.Post("/api/apply", sv.headers(), "{\"steps\": []" + huge + "}", "application/json");
  EXPECT_EQ(big->status, 413);
  EXPECT_EQ(sv.state()["version"], v0);
  EXPECT_EQ(test::store_digest(store), test::store_digest(synth_->store));
  // A burst of requests, some dropped by the client mid-way: the server goes on serving.
  for (int i = 0; i < 40; ++i) {
    httplib::Client burst("127.0.0.1", sv.port);
    burst.set_read_timeout(0, 1000);  // 1 ms: most give up before the view is rendered
    burst.Post("/api/view", sv.headers(), json{{"frame", i % 2}, {"view", cam0}}.dump(),
               "application/json");
  }
  EXPECT_EQ(sv.post("/api/view", {{"frame", 0}, {"view", cam0}})->status, 200);
}

TEST_F(ServeTest, AViewIsTheBytesHvRunWritesForTheSameStep) {
  const std::string store = fresh_store("s");
  Served sv(store, dir_ / "edit.toml");
  const json view = {{"camera", "cam1"}, {"width", 240}, {"height", 180}};
  auto r = sv.post("/api/view", {{"frame", 1}, {"view", view}});
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
  const std::string job = dir_ / "render.toml";
  test::write_text(job,
                   "[job]\nstore = \"" + store + "\"\n[[step]]\nop = \"ops.slice\"\n" +
                       view_step_toml(ViewSpec{"cam1", {}, {}, 240, 180}, dir_ / "out-{frame}"));
  Job parsed;
  ASSERT_TRUE(parse_job(job, {}, &parsed).is_ok());
  RunOptions ro;
  ro.mem_bytes = size_t{256} << 20;
  RunReport rep;
  ASSERT_TRUE(run_job(parsed, ro, &rep).is_ok());
  EXPECT_EQ(r->body, test::read_text(dir_ / "out-1.png"));
  // A draft while the camera moves: from fewer samples, so not the job's bytes (and said so).
  auto draft = sv.post("/api/view", {{"frame", 1}, {"view", view}, {"draft", true}});
  ASSERT_EQ(draft->status, 200);
  EXPECT_EQ(draft->body == r->body, false) << "a draft is made of fewer samples";
  EXPECT_EQ(sv.post("/api/view", {{"frame", 1}, {"view", view}, {"draft", "yes"}})->status, 400);
  // The space-time slice of a line drawn in cam0 (Sect. 3.2): the bytes of the same steps in a job.
  auto sl = sv.post("/api/slice_view",
                    {{"slice", {{"camera", "cam0"}, {"from", {10, 60}}, {"to", {150, 60}}}},
                     {"width", 160},
                     {"height", 80}});
  ASSERT_EQ(sl->status, 200) << sl->body;
  const Job sj = job_at(
      dir_ / "slice.toml",
      "[job]\nstore = \"" + store +
          "\"\n[[step]]\nop = \"ops.slice\"\nkind = \"line\"\n"
          "camera = \"cam0\"\nfrom = [10, 60]\nto = [150, 60]\n[[step]]\nop = \"render.splat\"\n"
          "camera = \"auto\"\nwidth = 160\nheight = 80\nexr = false\noutput = \"" +
          (dir_ / "slice") + "\"\n");
  RunReport srep;
  ASSERT_TRUE(run_job(sj, ro, &srep).is_ok());
  EXPECT_EQ(sl->body, test::read_text(dir_ / "slice.png"));
  EXPECT_EQ(sv.post("/api/slice_view",
                    {{"slice", {{"camera", "cam9"}, {"from", {10, 60}}, {"to", {150, 60}}}},
                     {"width", 160},
                     {"height", 80}})
                ->status,
            400);
  EXPECT_EQ(
      sv.post("/api/slice_view",
              {{"slice", {{"camera", "cam0"}, {"from", {10, 60}}}}, {"width", 160}, {"height", 80}})
          ->status,
      400);
}

TEST_F(ServeTest, PaintCutUndoRedoSaveAndTheJobReplaysBitIdentically) {
  const std::string store = fresh_store("s");
  const std::string job = dir_ / "edit.toml";
  json mask_view_png;
  std::string shown_mask, shown_render;
  const json virt = virtual_view({0.6, 1.6, 1.4}, {-1.1, 0.9, -0.6}, 200, 150);
  {
    Served sv(store, job);
    // Strokes in two views: a capture camera at another size than its own, and a virtual one.
    const json cam = {{"camera", "cam0"}, {"width", 240}, {"height", 180}};
    json roi = json::array(), object = json::array(), background = json::array();
    std::map<std::string, std::vector<bool>> truth;
    for (const json& v : {cam, virt}) {
      auto ids = sv.post("/api/view", {{"frame", 0}, {"view", v}, {"mode", "ids"}});
      ASSERT_EQ(ids->status, 200) << ids->body;
      int w = 0, h = 0;
      const std::vector<uint8_t> px = decode_png(ids->body, dir_.path(), &w, &h);
      truth[v.dump()] = figure_pixels(px, w, h);
      strokes_on(v, truth[v.dump()], w, h, &roi, &object, &background);
    }
    const uint64_t v0 = sv.state()["version"];
    auto cut_with = [&](const json& bg, const json& extra) {
      json options = {{"name", "fig"},
                      {"frames", {0, 1}},
                      {"roi_marquees", roi},
                      {"object_strokes", object},
                      {"background_strokes", bg}};
      options.update(extra);
      return sv.post("/api/apply",
                     {{"steps",
                       {{{"op", "ops.select.graphcut"},
                         {"comment", "the figure, painted in cam0 and a virtual view"},
                         {"options", options}}}}});
    };
    // A cut, then one that changes only its strokes (a background stroke taken back): it
    // refines the kept graph, as does one with another brush radius. One that changes
    // anything else (k) builds the graph again. The replay below cuts each afresh and must write
    // the same store.
    auto graph_kept = [](const httplib::Result& r) {
      return json::parse(r->body)["steps"][0]["details"]["graph_kept"];
    };
    json fewer = background;
    fewer.erase(fewer.begin());
    for (const auto& [bg, extra, kept] :
         {std::tuple{fewer, json::object(), false}, std::tuple{background, json::object(), true},
          std::tuple{background, json{{"radius", 0.04}}, true},
          std::tuple{background, json{{"k", 6}}, false}}) {
      auto c = cut_with(bg, extra);
      ASSERT_EQ(c->status, 200) << c->body;
      EXPECT_EQ(graph_kept(c), kept) << c->body;
      const json d = json::parse(c->body)["steps"][0];
      std::printf("[ figures  ] hv serve cut %s: the cut %.3f s of the Apply's %.3f s\n",
                  kept ? "refining the kept graph" : "building its graph",
                  d["seconds"].get<double>(), json::parse(c->body)["seconds"].get<double>());
    }
    auto cut = cut_with(background, json::object());  // the cut shown below
    ASSERT_EQ(cut->status, 200) << cut->body;
    const json out = json::parse(cut->body);
    EXPECT_FALSE(graph_kept(cut));
    EXPECT_EQ(out["version"], v0 + 5);
    for (const json& v : {cam, virt}) {
      auto m =
          sv.post("/api/view", {{"frame", 0}, {"view", v}, {"mode", "mask"}, {"selection", "fig"}});
      ASSERT_EQ(m->status, 200);
      int w = 0, h = 0;
      const std::vector<uint8_t> px = decode_png(m->body, dir_.path(), &w, &h);
      std::vector<bool> sel(static_cast<size_t>(w) * h);
      for (size_t i = 0; i < sel.size(); ++i) sel[i] = px[4 * i] > 127;
      const double q = iou(sel, truth[v.dump()]);
      std::printf("[ figures  ] hv serve cut, view %s: IoU %.4f against the ground truth\n",
                  v.contains("camera") ? "cam0" : "virtual", q);
      EXPECT_GE(q, 0.9);
    }
    // Undo and redo walk the store's versions; the cuts' selection goes and comes back.
    for (int i = 0; i < 5; ++i) ASSERT_EQ(sv.post("/api/undo", json::object())->status, 200);
    json s = sv.state();
    EXPECT_TRUE(s["selections"].empty() || s["selections"][0]["name"] != "fig");
    EXPECT_FALSE(s["can_undo"]);
    EXPECT_EQ(test::store_digest(store), test::store_digest(synth_->store));
    for (int i = 0; i < 5; ++i) ASSERT_EQ(sv.post("/api/redo", json::object())->status, 200);
    s = sv.state();
    ASSERT_EQ(s["selections"].size(), 1u);
    EXPECT_EQ(s["selections"][0]["name"], "fig");
    // A clone of it: first its preview, which writes nothing and shows what Apply then
    // makes (to within a few pixels: the moved samples meet the splatter in another order).
    const json clone_step = {
        {"op", "edit.clone"},
        {"options", {{"selection", "fig"}, {"select_as", "twin"}, {"translate", {1.0, 0, 0}}}}};
    const std::string before_preview = test::store_digest(store);
    auto preview =
        sv.post("/api/preview_edit", {{"frame", 1}, {"view", cam}, {"step", clone_step}});
    ASSERT_EQ(preview->status, 200) << preview->body;
    EXPECT_EQ(test::store_digest(store), before_preview);
    json mixed = clone_step;
    mixed["options"]["spacetime_axis"] = "x";
    mixed["options"]["spacetime_degrees"] = 30;
    EXPECT_EQ(sv.post("/api/preview_edit", {{"frame", 1}, {"view", cam}, {"step", mixed}})->status,
              400);
    EXPECT_EQ(
        sv.post("/api/preview_edit", {{"frame", 1}, {"view", cam}, {"step", {{"op", "ops.slice"}}}})
            ->status,
        400);
    auto clone = sv.post("/api/apply", {{"steps", {clone_step}}});
    ASSERT_EQ(clone->status, 200) << clone->body;
    {
      int w = 0, h = 0, w2 = 0, h2 = 0;
      const std::vector<uint8_t> a = decode_png(preview->body, dir_.path(), &w, &h);
      const std::vector<uint8_t> b = decode_png(
          sv.post("/api/view", {{"frame", 1}, {"view", cam}})->body, dir_.path(), &w2, &h2);
      ASSERT_EQ(a.size(), b.size());
      size_t off = 0;
      for (size_t i = 0; i < a.size(); i += 4) {
        int d = 0;
        for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[i + k]) - int(b[i + k])));
        off += d > 16;
      }
      std::printf(
          "[ figures  ] the clone's preview against the applied clone: %.2f %% of pixels differ by "
          "more than 16\n",
          100.0 * off / (a.size() / 4));
      EXPECT_LT(off, a.size() / 4 / 50);  // under 2 %
    }
    ASSERT_EQ(sv.post("/api/save", json::object())->status, 200);
    shown_mask =
        sv.post("/api/view", {{"frame", 1}, {"view", virt}, {"mode", "mask"}, {"selection", "fig"}})
            ->body;
    shown_render = sv.post("/api/view", {{"frame", 1}, {"view", virt}})->body;
  }
  // The saved job: readable TOML, its comment, view steps the strokes name.
  const std::string text = test::read_text(job);
  EXPECT_NE(text.find("# the figure, painted in cam0 and a virtual view"), std::string::npos)
      << text;
  EXPECT_NE(text.find("camera = \"matrix\""), std::string::npos);
  // hv run on a fresh copy of the original store: the same store, bit for bit, and the
  // view steps render what the page showed.
  const std::string replay = fresh_store("replay");
  const test::RunResult r =
      test::run_hv("run " + job + " --set store=" + replay + " --mem 256M -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(replay), test::store_digest(store));
  const std::string views = dir_ / "edit-views";
  ASSERT_TRUE(fs::exists(views + "/view-2-0001.png")) << test::folder_digest(views);
  EXPECT_EQ(test::read_text(views + "/view-2-0001.png"), shown_render);
  // And the page opens the saved job again: its steps are there, and more append.
  {
    Served sv(store, job);
    const json s = sv.state();
    EXPECT_EQ(s["steps"].size(), 9u)
        << s["steps"].dump();  // the slice, 2 views, the 5 cuts, the clone
  }
}

// The basic tools on a virtual view (ops.select view = the view's render step), and the
// progress of the Apply arriving as server-sent events (/api/events).
TEST_F(ServeTest, AMarqueeOnAVirtualViewSelectsWhatItEnclosesAndProgressStreams) {
  const std::string store = fresh_store("s");
  const std::string job = dir_ / "edit.toml";
  const json virt = virtual_view({0.6, 1.6, 1.4}, {-1.1, 0.9, -0.6}, 200, 150);
  int w = 0, h = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  std::string shown_mask;
  {
    Served sv(store, job);
    auto ids = sv.post("/api/view", {{"frame", 0}, {"view", virt}, {"mode", "ids"}});
    ASSERT_EQ(ids->status, 200) << ids->body;
    const std::vector<uint8_t> id_px = decode_png(ids->body, dir_.path(), &w, &h);
    const std::vector<bool> fig = figure_pixels(id_px, w, h);
    x0 = w, y0 = h, x1 = -1, y1 = -1;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (fig[y * w + x])
          x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
    ASSERT_GT(x1 - x0, 8);
    // Progress as the page reads it: events until the Apply has started and ended.
    std::vector<json> events;
    std::thread listen([&] {
      httplib::Client c("127.0.0.1", sv.port);
      c.set_read_timeout(60, 0);
      std::string buf;
      bool saw_busy = false;
      c.Get("/api/events", sv.headers(), [&](const char* data, size_t n) {
        buf.append(data, n);
        for (size_t e = buf.find("\n\n"); e != std::string::npos; e = buf.find("\n\n")) {
          const std::string ev = buf.substr(0, e);
          buf.erase(0, e + 2);
          if (ev.rfind("data: ", 0) != 0) continue;
          events.push_back(json::parse(ev.substr(6)));
          saw_busy = saw_busy || events.back().value("busy", false);
          if (saw_busy && !events.back().value("busy", true)) return false;  // it ended
        }
        return true;
      });
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the stream is open
    auto r = sv.post("/api/apply", {{"steps",
                                     {{{"op", "ops.select"},
                                       {"comment", "a marquee on a virtual view"},
                                       {"options",
                                        {{"name", "box"},
                                         {"tool", "marquee"},
                                         {"view", virt},
                                         {"frame", 0},
                                         {"frames", {0, 1}},
                                         {"rect", {x0, y0, x1, y1}}}}}}}});
    ASSERT_TRUE(r) << httplib::to_string(r.error());
    ASSERT_EQ(r->status, 200) << r->body;
    listen.join();
    ASSERT_GE(events.size(), 2u);
    EXPECT_TRUE(std::any_of(events.begin(), events.end(),
                            [](const json& e) { return e.value("busy", false); }));
    EXPECT_FALSE(events.back().value("busy", true));
    // What the marquee encloses in its view is selected, hidden surfaces included; what
    // lies outside it is not (a splat's rim of 2 pixels aside).
    shown_mask =
        sv.post("/api/view", {{"frame", 0}, {"view", virt}, {"mode", "mask"}, {"selection", "box"}})
            ->body;
    const std::vector<uint8_t> px = decode_png(shown_mask, dir_.path(), &w, &h);
    size_t in = 0, in_sel = 0, out = 0, out_sel = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const bool sel = px[4 * (static_cast<size_t>(y) * w + x)] > 127;
        if (x >= x0 + 2 && x <= x1 - 2 && y >= y0 + 2 && y <= y1 - 2) in++, in_sel += sel;
        if (x < x0 - 3 || x > x1 + 3 || y < y0 - 3 || y > y1 + 3) out++, out_sel += sel;
      }
    }
    std::printf(
        "[ figures  ] marquee on a virtual view: %.2f %% of its inside selected, %.3f %% of its "
        "outside\n",
        100.0 * in_sel / in, 100.0 * out_sel / out);
    EXPECT_GE(in_sel, in * 98 / 100);
    EXPECT_LE(out_sel, out / 200);
    // Where the transform handles sit: the selection's centre at a frame, inside the store.
    auto centre = sv.post("/api/selection_centre", {{"selection", "box"}, {"frame", 0}});
    ASSERT_EQ(centre->status, 200) << centre->body;
    const json c = json::parse(centre->body);
    const json bounds = sv.state()["bounds"];
    EXPECT_GT(c["samples"].get<uint64_t>(), 0u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(c["centre"][k].get<double>(), bounds[k].get<double>());
      EXPECT_LE(c["centre"][k].get<double>(), bounds[k + 3].get<double>());
    }
    EXPECT_EQ(sv.post("/api/selection_centre", {{"selection", "nope"}, {"frame", 0}})->status, 400);
    EXPECT_EQ(sv.post("/api/selection_centre", {{"selection", "box"}, {"frame", 99}})->status, 400);
    EXPECT_EQ(sv.post("/api/selection_centre", {{"selection", "box"}})->status, 400);
    ASSERT_EQ(sv.post("/api/save", json::object())->status, 200);
  }
  // The saved step names the view's render step, and hv run replays it bit for bit.
  const std::string text = test::read_text(job);
  EXPECT_NE(text.find("view = 2"), std::string::npos) << text;
  const std::string replay = fresh_store("replay");
  const test::RunResult run =
      test::run_hv("run " + job + " --set store=" + replay + " --mem 256M -q");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(test::store_digest(replay), test::store_digest(store));
}

// The preview of maps that mix space into time and of keyframed animation: the edit's own
// mapper, from every frame that lands on the one shown, so it shows what Apply writes.
// The selection "fig": spheres about the walking figure at frames 0 and 1.
void select_figure(Served& sv) {
  auto sel = sv.post("/api/apply", {{"steps",
                                     {{{"op", "ops.select"},
                                       {"options",
                                        {{"name", "fig"},
                                         {"tool", "spheres"},
                                         {"radius", 0.35},
                                         {"spheres",
                                          {-1.1, 1.2, -0.6, 0, -1.1, 0.5, -0.6, 0, -1.1, 1.2, -0.6,
                                           1, -1.1, 0.5, -0.6, 1}}}}}}}});
  ASSERT_EQ(sel->status, 200) << sel->body;
}

// An edit's preview at frame 1 through cam0, then the edit applied: the view after it
// differs from the preview in under a hundredth of the pixels the edit changed (by more than
// 16 levels), and the edit changes over 1 % of the view.
void expect_preview_shows_apply(Served& sv, const json& step, const std::string& dir) {
  const json cam = {{"camera", "cam0"}};
  auto preview = sv.post("/api/preview_edit", {{"frame", 1}, {"view", cam}, {"step", step}});
  ASSERT_EQ(preview->status, 200) << preview->body;
  const std::string before = sv.post("/api/view", {{"frame", 1}, {"view", cam}})->body;
  auto applied = sv.post("/api/apply", {{"steps", {step}}});
  ASSERT_EQ(applied->status, 200) << applied->body;
  const std::string after = sv.post("/api/view", {{"frame", 1}, {"view", cam}})->body;
  int w = 0, h = 0;
  const std::vector<uint8_t> p = decode_png(preview->body, dir, &w, &h);
  const std::vector<uint8_t> a = decode_png(after, dir, &w, &h);
  const std::vector<uint8_t> b = decode_png(before, dir, &w, &h);
  ASSERT_EQ(p.size(), a.size());
  if (getenv("HV_DUMP")) {
    static int n = 0;
    std::ofstream(std::string("/tmp/pv") + std::to_string(n) + "-preview.png") << preview->body;
    std::ofstream(std::string("/tmp/pv") + std::to_string(n++) + "-after.png") << after;
  }
  size_t off = 0, changed = 0;
  for (size_t i = 0; i < p.size(); i += 4) {
    int d = 0, e = 0;
    for (int k = 0; k < 3; ++k) {
      d = std::max(d, std::abs(int(p[i + k]) - int(a[i + k])));
      e = std::max(e, std::abs(int(b[i + k]) - int(a[i + k])));
    }
    off += d > 16;
    changed += e > 16;
  }
  std::printf(
      "[ figures  ] %s preview against the applied edit: %.2f %% of pixels differ by more than "
      "16 (the edit changed %.2f %%)\n",
      step["op"].get<std::string>().c_str(), 100.0 * off / (p.size() / 4),
      100.0 * changed / (p.size() / 4));
  EXPECT_GT(changed, p.size() / 4 / 100);  // the edit shows: over 1 % of the view changes
  EXPECT_LT(off * 100, changed);           // and the preview has it: within a hundredth of that
}

TEST_F(ServeTest, APreviewOfAMixingOrAnimatedEditShowsWhatApplyWrites) {
  const std::string store = fresh_store("s");
  Served sv(store, dir_ / "edit.toml");
  select_figure(sv);
  const json cam = {{"camera", "cam0"}};
  // t' = t + 0.02 x + 0.06 s (frames of one instant spread over about two), moved 0.5 in x.
  const json mixing = {
      {"op", "edit.transform"},
      {"options", {{"selection", "fig"}, {"matrix", {1, 0, 0, 0, 0.5, 0,    1, 0, 0, 0,
                                                     0, 0, 1, 0, 0,   0.02, 0, 0, 1, 0.06}}}}};
  const json animated = {{"op", "edit.clone"},
                         {"options",
                          {{"selection", "fig"},
                           {"select_as", "twin"},
                           {"translate", {0.8, 0, 0}},
                           {"keyframes", {0, 0, 0, 0, 0, 1, 0.4, 0, 0, 40}}}}};
  // Slow motion: each source frame lands on two (the preview's frame 1 shows frame 0's).
  const json slow = {
      {"op", "edit.transform"},
      {"options", {{"selection", "fig"}, {"time_scale", 2}, {"translate", {0.6, 0, 0}}}}};
  for (const json& step : {mixing, animated, slow}) {
    expect_preview_shows_apply(sv, step, dir_.path());
    ASSERT_EQ(sv.post("/api/undo", json::object())->status, 200);
  }
  // A map that gathers more frames than a preview reads, or sends every time to one
  // instant, is refused with the reason; Apply would still run it.
  json flat = mixing;
  flat["options"]["matrix"] = {1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0.04};
  auto refused = sv.post("/api/preview_edit", {{"frame", 1}, {"view", cam}, {"step", flat}});
  EXPECT_EQ(refused->status, 400) << refused->body;
}

// Copy, cut and paste, here and from another store: a cut and a paste are previewed
// (the paste's samples read from the clipboard or the other store, in its units) and
// Apply writes what the preview showed; the saved job replays bit for bit.
TEST_F(ServeTest, CopyCutAndPasteShowTheirResultFirstAndReplay) {
  const std::string store = fresh_store("s"), other = fresh_store("other");
  const std::string job = dir_ / "clip.toml";
  {
    Served sv(store, job);
    select_figure(sv);
    auto copy = sv.post(
        "/api/apply",
        {{"steps",
          {{{"op", "edit.copy"}, {"options", {{"selection", "fig"}, {"clipboard", "cb"}}}}}}});
    ASSERT_EQ(copy->status, 200) << copy->body;
    // No clipboard of that name: the preview says so, and nothing is written.
    auto none = sv.post("/api/preview_edit",
                        {{"frame", 1},
                         {"view", {{"camera", "cam0"}}},
                         {"step", {{"op", "edit.paste"}, {"options", {{"clipboard", "nope"}}}}}});
    EXPECT_EQ(none->status, 400);
    EXPECT_NE(none->body.find("no clipboard 'nope'"), std::string::npos) << none->body;
    const json cut = {{"op", "edit.cut"},
                      {"options", {{"selection", "fig"}, {"clipboard", "cb2"}}}};
    const json paste = {{"op", "edit.paste"},
                        {"options",
                         {{"clipboard", "cb"},
                          {"select_as", "pasted"},
                          {"translate", {0.9, 0, 0}},
                          {"time_shift", 1}}}};
    const json from = {{"op", "edit.paste"},
                       {"options",
                        {{"from", other},
                         {"selection", ""},
                         {"select_as", "room"},
                         {"translate", {0, 0, 0.7}},
                         {"rotate", {0, 20, 0}}}}};
    expect_preview_shows_apply(sv, cut, dir_.path());
    ASSERT_EQ(sv.post("/api/undo", json::object())->status, 200);
    expect_preview_shows_apply(sv, paste, dir_.path());
    expect_preview_shows_apply(sv, from, dir_.path());
    ASSERT_EQ(sv.post("/api/save", json::object())->status, 200);
  }
  const std::string replay = fresh_store("replay");
  const test::RunResult r =
      test::run_hv("run " + job + " --set store=" + replay + " --mem 256M -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(test::store_digest(replay), test::store_digest(store));
}

TEST_F(ServeTest, TheRenderPanelRunsARenderStepUnderTheJobsFolderAndKeepsIt) {
  const std::string store = fresh_store("s");
  const std::string job = dir_ / "edit.toml";
  Served sv(store, job);
  const json virt = virtual_view({0.6, 1.6, 1.4}, {-1.1, 0.9, -0.6}, 96, 72);
  json options = virt;
  options["camera"] = "matrix";
  options["output"] = "renders/f-{frame:04}";
  options["exr"] = false;
  auto r =
      sv.post("/api/render",
              {{"step", {{"op", "render.splat"}, {"options", options}, {"comment", "a render"}}}});
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(r->body)["outputs"].size(), 2u);  // both frames
  EXPECT_TRUE(fs::exists(dir_ / "renders/f-0001.png"));
  // The same pixels the view shows.
  EXPECT_EQ(test::read_text(dir_ / "renders/f-0001.png"),
            sv.post("/api/view", {{"frame", 1}, {"view", virt}})->body);
  for (const char* bad :
       {"/tmp/elsewhere-{frame}", "../up-{frame}", "renders/../../up-{frame}", ""}) {
    options["output"] = bad;
    auto refused =
        sv.post("/api/render", {{"step", {{"op", "render.splat"}, {"options", options}}}});
    EXPECT_EQ(refused->status, 400) << bad;
    EXPECT_NE(refused->body.find("output"), std::string::npos) << refused->body;
  }
  options["output"] = "renders/g-{frame}";
  auto edit = sv.post("/api/render",
                      {{"step", {{"op", "edit.delete"}, {"options", {{"selection", "x"}}}}}});
  EXPECT_EQ(edit->status, 400);
  ASSERT_EQ(sv.post("/api/save", json::object())->status, 200);
  const std::string text = test::read_text(job);
  EXPECT_NE(text.find("# a render"), std::string::npos) << text;
  EXPECT_NE(text.find("renders/f-{frame:04}"), std::string::npos) << text;
  Job parsed;
  EXPECT_TRUE(parse_job(job, {{"store", store}}, &parsed).is_ok());
}

// The runner's cancel hook, which the page's Cancel sets: asked before each store write and
// each unit, it stops the run with nothing written.
TEST_F(ServeTest, ACancelledRunWritesNothing) {
  const std::string store = fresh_store("s");
  const Job parsed = job_at(
      dir_ / "cancel.toml",
      "[job]\nstore = \"" + store +
          "\"\n[[step]]\nop = \"ops.select\"\nname = \"b\"\n"
          "tool = \"spheres\"\nspheres = [0, 1, 0, 0]\nradius = 0.5\n[[step]]\nop = \"ops.slice\"\n"
          "[[step]]\nop = \"render.splat\"\ncamera = \"cam0\"\nexr = false\noutput = \"" +
          (dir_ / "c-{frame}") + "\"\n");
  RunOptions ro;
  ro.mem_bytes = size_t{256} << 20;
  ro.cancelled = [] { return true; };
  ro.journal = dir_ / "cancel.journal";
  RunReport rep;
  const Status s = run_job(parsed, ro, &rep);
  EXPECT_TRUE(s.is_busy()) << s.to_string();
  EXPECT_NE(s.message().find("cancelled"), std::string::npos);
  EXPECT_EQ(test::store_digest(store), test::store_digest(synth_->store));
  EXPECT_FALSE(fs::exists(dir_ / "c-0.png"));
  // Cancelled after the store write, before the frames: the write stays (it committed),
  // no frame is written, and --resume does the rest.
  fs::remove(dir_ / "cancel.journal");
  int asked = 0;
  ro.cancelled = [&asked] { return ++asked > 1; };
  EXPECT_TRUE(run_job(parsed, ro, &rep).is_busy());
  EXPECT_FALSE(fs::exists(dir_ / "c-0.png"));
  ro.cancelled = nullptr;
  ro.resume = true;
  RunReport rest;
  ASSERT_TRUE(run_job(parsed, ro, &rest).is_ok());
  EXPECT_EQ(rest.units_skipped, 1);  // the selection, committed before the cancel
  EXPECT_TRUE(fs::exists(dir_ / "c-1.png"));
  // Cancelled inside a graph cut (the runner asks once before the step, the cut between
  // its parts): the step stops, its transaction is aborted, the store reads as it did.
  {
    const std::string store1 = fresh_store("s1");
    const Job cut_job =
        job_at(dir_ / "cut.toml",
               "[job]\nstore = \"" + store1 +
                   "\"\n[[step]]\nop = \"ops.select.graphcut\"\nname = \"fig\"\n"
                   "roi = [-2.0, 0.0, -1.3, 1.0, 2.0, 0.1]\n"
                   "object = [-1.1, 1.2, -0.6, 0, -1.1, 1.6, -0.6, 0, -1.1, 0.5, -0.6, 0]\n"
                   "background = [-1.8, 0.02, -0.6, 0, 0.0, 0.02, -0.6, 0, -0.5, 0.02, -1.0, 0]\n"
                   "radius = 0.08\n");
    // Checks: the runner's before the step (1), the cut's before each of the 2 frames it
    // reads (2, 3), before its graph is built (4), before the max-flow (5), after it (6).
    for (int at : {2, 3, 4, 5, 6}) {
      int calls = 0;
      RunOptions co;
      co.mem_bytes = size_t{256} << 20;
      co.journal = dir_ / "cut.journal";
      fs::remove(co.journal);
      co.cancelled = [&calls, at] { return ++calls >= at; };
      RunReport cr;
      const Status cs = run_job(cut_job, co, &cr);
      EXPECT_TRUE(cs.is_busy()) << at << ": " << cs.to_string();
      EXPECT_NE(cs.message().find("graph cut was stopped"), std::string::npos) << cs.to_string();
      EXPECT_EQ(test::store_digest(store1), test::store_digest(synth_->store));
    }
    int calls = 0;  // and uncancelled, the same job cuts
    RunOptions co;
    co.mem_bytes = size_t{256} << 20;
    co.journal = dir_ / "cut.journal";
    fs::remove(co.journal);
    co.cancelled = [&calls] { return ++calls > 1000; };
    RunReport cr;
    const Status cs = run_job(cut_job, co, &cr);
    EXPECT_TRUE(cs.is_ok()) << cs.to_string();
    EXPECT_EQ(calls, 6);
  }
  // The page's Cancel while a cut runs: either it came in time, and the store reads as it
  // did, or the cut had finished. Nothing else.
  const std::string store2 = fresh_store("s2");
  Served sv(store2, dir_ / "edit.toml");
  const json cam0 = {{"camera", "cam0"}};
  json result;
  std::thread cut([&] {
    auto r = sv.post("/api/apply", {{"steps",
                                     {{{"op", "ops.select.graphcut"},
                                       {"options",
                                        {{"name", "fig"},
                                         {"roi", {-9, -9, -9, 9, 9, 9}},
                                         {"object", {-1.1, 1.2, -0.6, 0}},
                                         {"background", {-1.8, 0.02, -0.6, 0, 0.5, 0.02, -1.0, 0}},
                                         {"radius", 0.1}}}}}}});
    result = json{{"status", r->status}, {"body", json::parse(r->body)}};
  });
  bool asked_to_cancel = false;
  for (int i = 0; i < 3000 && !asked_to_cancel; ++i) {
    httplib::Client c("127.0.0.1", sv.port);
    auto p = c.Get("/api/progress", sv.headers());
    if (p && json::parse(p->body).value("busy", false)) {
      asked_to_cancel = json::parse(sv.post("/api/cancel", json::object())->body)["cancelling"];
    }
    if (!asked_to_cancel) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  cut.join();
  std::printf("[ figures  ] cancel during a cut: asked %d, answer %d %s\n", asked_to_cancel,
              result["status"].get<int>(), result["body"].value("error", "").c_str());
  if (result["status"] == 409) {
    EXPECT_NE(result["body"]["error"].get<std::string>().find("cancelled"), std::string::npos);
    EXPECT_EQ(test::store_digest(store2), test::store_digest(synth_->store));
    EXPECT_FALSE(sv.state()["can_undo"]);
  } else {
    EXPECT_EQ(result["status"], 200) << result.dump();
  }
}

TEST_F(ServeTest, ABusyStoreIsReportedAndNothingChanges) {
  const std::string store = fresh_store("s");
  Served sv(store, dir_ / "edit.toml");
  std::unique_ptr<Store> writer;  // another hv holding the store's writer lock
  ASSERT_TRUE(Store::open(Env::posix(), store, OpenMode::kWriter, 1 << 20, &writer).is_ok());
  auto r = sv.post(
      "/api/apply",
      {{"steps",
        {{{"op", "ops.select"},
          {"options",
           {{"name", "box"}, {"tool", "spheres"}, {"spheres", {0, 1, 0, 0}}, {"radius", 0.5}}}}}}});
  EXPECT_EQ(r->status, 409) << r->body;
  EXPECT_EQ(json::parse(r->body)["code"], "busy");
  writer.reset();
  EXPECT_EQ(test::store_digest(store), test::store_digest(synth_->store));
  r = sv.post(
      "/api/apply",
      {{"steps",
        {{{"op", "ops.select"},
          {"options",
           {{"name", "box"}, {"tool", "spheres"}, {"spheres", {0, 1, 0, 0}}, {"radius", 0.5}}}}}}});
  EXPECT_EQ(r->status, 200) << r->body;
}

// `hv serve` as its own process (the memory test measures its peak RSS): started on a free
// port, its URL read from its output.
struct ServeProcess {
  pid_t pid = -1;
  int port = 0;
  std::string token;
  ServeProcess(const std::string& store, const std::string& job, const std::string& mem) {
    int fd[2];
    if (pipe(fd) != 0) throw std::runtime_error("pipe");
    pid = fork();
    if (pid == 0) {
      dup2(fd[1], 1);
      close(fd[0]);
      execl(HV_BINARY, "hv", "serve", store.c_str(), "--job", job.c_str(), "--mem", mem.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fd[1]);
    std::string out;
    char buf[256];
    for (ssize_t n; out.find('\n') == std::string::npos && (n = read(fd[0], buf, sizeof buf)) > 0;)
      out.append(buf, n);
    close(fd[0]);
    const size_t p = out.find("127.0.0.1:"), t = out.find("token=");
    if (p == std::string::npos || t == std::string::npos)
      throw std::runtime_error("hv serve printed: " + out);
    port = std::stoi(out.substr(p + 10));
    token = out.substr(t + 6, 32);
  }
  ~ServeProcess() {
    kill(pid, SIGTERM);
    int st = 0;
    waitpid(pid, &st, 0);
  }
  uint64_t peak_rss() const {  // VmHWM
    std::ifstream f("/proc/" + std::to_string(pid) + "/status");
    for (std::string l; std::getline(f, l);) {
      if (l.rfind("VmHWM:", 0) == 0) return std::stoull(l.substr(6)) * 1024;
    }
    return 0;
  }
  httplib::Result post(const std::string& path, const json& body) const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(300);
    return c.Post(path.c_str(), {{"X-HV-Token", token}}, body.dump(), "application/json");
  }
};

// Memory is a contract: a session of views of every frame, a drag, a cut and a render of
// every frame, on a store whose decoded samples are several times --mem, stays under
// --mem plus the fixed overhead of the process (the same server's peak after one view of
// a one-frame store).
TEST(ServeMemory, ASessionStaysUnderTheBudget) {
  test::ScratchDir d("serve-memory");
  test::SynthStore big(test::synth_options(2, 320, 240, 40));
  test::SynthStore tiny(test::synth_options(2, 64, 48, 1));
  const json cam0 = {{"camera", "cam0"}, {"width", 640}, {"height", 480}};
  uint64_t overhead = 0;
  {
    ServeProcess sv(tiny.store, d / "tiny.toml", "1G");
    ASSERT_EQ(sv.post("/api/view", {{"frame", 0}, {"view", cam0}})->status, 200);
    overhead = sv.peak_rss();
  }
  const uint64_t mem = 192ull << 20;
  ServeProcess sv(big.store, d / "edit.toml", "192M");
  for (int f = 0; f < 40; ++f) {
    auto r = sv.post("/api/view", {{"frame", f}, {"view", cam0}});
    ASSERT_EQ(r->status, 200) << r->body;
  }
  const uint64_t after_views = sv.peak_rss();
  for (int i = 0; i < 8; ++i) {
    json v = virtual_view({0.4 * i - 1.0, 1.6, 1.4}, {-1.1, 0.9, -0.6}, 640, 480);
    ASSERT_EQ(sv.post("/api/view", {{"frame", 20}, {"view", v}})->status, 200);
  }
  auto cut =
      sv.post("/api/apply",
              {{"steps",
                {{{"op", "ops.select.graphcut"},
                  // The figure's first frames (it walks +x at 0.55 m/s from x = -1.1), in windows.
                  {"options",
                   {{"name", "fig"},
                    {"roi", {-1.7, 0.0, -1.0, -0.4, 2.0, -0.2}},
                    {"frames", {0, 11}},
                    {"object", {-1.1, 1.2, -0.6, 0, -1.1, 1.6, -0.6, 0, -1.1, 0.5, -0.6, 0}},
                    {"background", {-1.6, 0.02, -0.6, 0, -0.6, 0.02, -0.9, 0, -1.1, 0.02, -0.3, 0}},
                    {"radius", 0.08}}}}}}});
  ASSERT_EQ(cut->status, 200) << cut->body;
  const uint64_t after_cut = sv.peak_rss();
  ASSERT_EQ(sv.post("/api/view",
                    {{"frame", 5}, {"view", cam0}, {"mode", "selection"}, {"selection", "fig"}})
                ->status,
            200);
  json render = {{"camera", "cam1"}, {"output", "frames/f-{frame:04}"}, {"exr", false}};
  ASSERT_EQ(
      sv.post("/api/render", {{"step", {{"op", "render.splat"}, {"options", render}}}})->status,
      200);
  const uint64_t peak = sv.peak_rss();
  std::printf(
      "[ figures  ] peak RSS after the views %.1f MiB, after the cut %.1f MiB, after the render "
      "%.1f MiB\n",
      after_views / 1048576.0, after_cut / 1048576.0, peak / 1048576.0);
  const uint64_t decoded = test::store_hypersurfels(big.store) * sizeof(Hypersurfel);
  std::printf(
      "[ figures  ] hv serve --mem 192 MiB: 49 views, a 12-frame cut, a 40-frame render: peak RSS "
      "%.1f MiB = "
      "fixed %.1f MiB + %.1f MiB; the store decodes to %.1f MiB\n",
      peak / 1048576.0, overhead / 1048576.0, (peak - std::min(peak, overhead)) / 1048576.0,
      decoded / 1048576.0);
  EXPECT_GE(decoded, 2 * mem) << "the data must be several times the budget";
  EXPECT_LE(peak, overhead + mem);
}

}  // namespace
}  // namespace hv
