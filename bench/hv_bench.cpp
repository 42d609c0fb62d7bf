// hv_bench: named workloads over hv's stages, printing figures (after LevelDB's
// db_bench). Each workload prints "name  metric  value  unit" lines; --json writes all.
// --compare runs the workloads that measure hv beside a peer or a limit on the same
// frames and ends with those ratios together (issue 12's side-by-side list).
//
//   ingest          synthesise a capture once, ingest it at 1 and 2 threads:
//                   pixels/s, surfels/s, MB/s written, bytes per hypersurfel
//   seq_write       a plain sequential write + fsync of the same bytes (the peer figure)
//   tile_read_cold  read every tile with the OS page cache dropped for the segments,
//                   against a plain read of the same block bytes
//   tile_read_hot   read every tile twice with a cache that holds them all; times pass 2
//   codec           bytes per hypersurfel and position error: zstd, zstd-q16, lossy (with and
//                   without the rig's tangent prediction), Draco q14/q16
//   slice_cold      every frame's time slice, page cache dropped, small tile cache:
//                   samples/s, and the ratio to a plain read of the same tile bytes
//   slice_warm      the same with every tile in the cache (second pass), against a memcpy
//                   of the decoded samples of the blocks the slices meet
//   splat           EWA splatting at 1024x768 of 1M and 10M splats, 1 and 2 threads, beside the
//                   nearest-point forward warp of the same samples (the floor)
//   graph           4D graph-cut object selection at about 100k, 1M and 5M nodes, 1 and 2
//                   threads: build and max-flow seconds, arcs, IoU against the synthetic
//                   ground truth; refinement (more strokes on the kept graph) against the
//                   first cut
//   graph_windowed  a 16-frame cut in temporal windows under a 192 MiB graph budget, then
//                   in one (run it alone: it reports the process's peak RSS)
//   store_open      open time of 1,000- and 10,000-frame stores (read, writer), and the
//                   memory an open reader holds (or, with --store, of a store of yours)
//   growth          ingest, full-sequence render and windowed cut at 25, 200 and 1,600 frames:
//                   time(8N) / time(N)
//   kdtree          nanoflann build, k-NN and radius queries/s over one frame, 1 and 2 threads
//   graph_pcl       PCL's MinCutSegmentation beside hv's cut on one frame's points and seeds:
//                   seconds and IoU of both (built where libpcl-dev is installed)
//   splat_msr       EWA splatting of the MSR sample's frame 0 at its cameras' own 1024x768
//                   views (about 4.6 pixels a splat), beside the forward warp
//   graph_msr       the Breakdancers cut of tests/ops/msr_cut_test.cpp (its strokes), and PCL's
//                   MinCutSegmentation with the same stroke samples where PCL is built: seconds
//                   and IoU on the ROI's samples against the hand-drawn masks' visual hull
//   composite       media: samples/s from a 1024x768 image over 24 frames, a 100-frame
//                   320x240 video and a textured 100k-triangle mesh over 24 frames, beside
//                   ingest's samples/s; a 1024x768 frame of them rendered with and without
//                   a directional light's shadows
//   render_sequence hv run of a fly-around over a sequence >= 10x --mem (run it alone:
//                   it reports the process's peak RSS)
//   quality         leave-one-out re-renders of every camera of --capture (or the synthetic
//                   capture) against its real image: PSNR, SSIM, coverage, beside a
//                   nearest-point forward warp and the camera's own samples (bench/quality.h)
//   startup         wall time and peak RSS of hv commands that touch no image, beside
//                   /bin/true, and of a tiny hv synth that loads the image plugin
#include <fcntl.h>
#include <malloc.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "bench/draco_codec.h"
#ifdef HV_BENCH_HAVE_OPEN3D
#include "bench/open3d_peer.h"
#endif
#ifdef HV_BENCH_HAVE_PCL
#include "bench/pcl_mincut.h"
#endif
#include "bench/quality.h"
#include "bench/startup.h"
#include "ingest/frame_images.h"
#include "ingest/ingest.h"
#include "ingest/msr_import.h"
#include "ingest/synth/synth.h"
#include "jobs/job.h"
#include "jobs/operators/support/screen_strokes.h"
#include "jobs/runner.h"
#include "jobs/system/huge_pages.h"
#include "jobs/system/resources.h"
#include "ops/media.h"
#include "ops/ops.h"
#include "render/render.h"
#include "render/shadow.h"
#include "store/image/image_file.h"
#include "store/spatial/neighbour_grid.h"
#include "store/spatial/surfel_kdtree.h"

namespace hv::bench {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Bench {
  std::string dir = "/tmp/hv-bench";
  SynthOptions synth;
  std::vector<int> threads = {1, 2};
  std::vector<std::string> graph_cases = {"100k", "1M", "5M"};  // --graph-cases
  int slice_passes = 1;  // --slice-passes: slice_warm's timed passes over every frame
  nlohmann::json results = nlohmann::json::object();
  double ingest_bytes_per_s = 0;
  uint64_t ingest_bytes = 0;

  void report(const std::string& workload, const std::string& metric, double value,
              const std::string& unit) {
    std::printf("%-16s %-34s %14.3f %s\n", workload.c_str(), metric.c_str(), value, unit.c_str());
    std::fflush(stdout);
    results[workload][metric] = value;
    if (unit == "x") ratios.push_back({workload, metric, value});
  }
  struct Ratio {
    std::string workload, metric;
    double value;
  };
  std::vector<Ratio>
      ratios;  // every figure in "x": hv beside a peer or a limit, printed again by --compare
  std::string
      quality_capture;  // --capture: the quality workload's footage ("": the synthetic capture)
  std::string measured_store;  // --store: store_open measures this store's open instead of its own
  int quality_frame = -1;
  std::string quality_dump;            // --dump: the scored views' PNGs
  std::string quality_truth;           // --truth: ground-truth views to score too
  double quality_depth_error = -1;     // --depth-error: every camera's, else the capture's
  std::string quality_codec = "zstd";  // --codec: the tile codec of the quality workload's stores
  std::string quality_grazing =
      "clamp";                 // --grazing: the quality workload's ingest (clamp or drop)
  SplatOptions quality_splat;  // --splat-scale, --lowpass, --cutoff, --colour-power, --view-power,
                               // --boundary-alpha, --depth-tolerance
  // The synthetic capture's folder: one per --supersample, each kept and reused.
  std::string capture_dir() const {
    return dir +
           (synth.supersample > 1 ? "/capture-ss" + std::to_string(synth.supersample) : "/capture");
  }
  std::string capture_path() const { return capture_dir() + "/capture.toml"; }
  std::string store_path() const { return dir + "/store"; }

  // With its ground-truth views (midway, above, dolly: hv synth --truth-views).
  Status ensure_capture(Capture* cap) {
    if (std::filesystem::exists(capture_path()) &&
        std::filesystem::exists(capture_dir() + "/truth/views.toml")) {
      return load_capture(capture_path(), cap);
    }
    SynthOptions o = synth;
    o.truth_views = {"midway", "above", "dolly"};
    return synthesise(o, capture_dir(), cap);
  }

  Status ingest() {
    Capture cap;
    HV_RETURN_IF_ERROR(ensure_capture(&cap));
    for (int t : threads) {
      std::filesystem::remove_all(store_path());
      std::unique_ptr<Store> store;
      StoreOptions so;
      so.grid.fps = cap.fps;
      HV_RETURN_IF_ERROR(Store::create(Env::posix(), store_path(), so, 1 << 20, &store));
      IngestOptions opt;
      opt.threads = t;
      IngestReport r;
      HV_RETURN_IF_ERROR(ingest_capture(cap, store.get(), opt, &r));
      const StoreSummary sum = store->summary();
      const std::string w = "ingest/t" + std::to_string(t);
      report(w, "seconds", r.seconds, "s");
      report(w, "pixels_per_s", r.backproject.pixels / r.seconds / 1e6, "Mpx/s");
      report(w, "surfels_per_s", r.surfels_written / r.seconds / 1e6, "M/s");
      report(w, "written_MB_per_s", r.bytes_written / r.seconds / 1e6, "MB/s");
      report(w, "bytes_per_hypersurfel", sum.bytes_per_hypersurfel(), "B");
      report(w, "frames_in_flight", r.frames_in_flight, "");
      ingest_bytes_per_s = r.bytes_written / r.seconds;
      ingest_bytes = r.bytes_written;
    }
    return Status::ok();
  }

  // Leave-one-out quality (bench/quality.h) on --capture, or on the synthetic capture.
  Status quality() {
    Capture cap;
    if (quality_capture.empty()) {
      HV_RETURN_IF_ERROR(ensure_capture(&cap));
    } else {
      HV_RETURN_IF_ERROR(load_capture(quality_capture, &cap));
    }
    // Its truth views: --truth, else the manifest hv synth --truth-views writes beside it.
    Capture truth;
    const std::string truth_path =
        !quality_truth.empty() ? quality_truth : cap.dir + "/truth/views.toml";
    const bool with_truth = !quality_truth.empty() || std::filesystem::exists(truth_path);
    if (with_truth) HV_RETURN_IF_ERROR(load_capture(truth_path, &truth));
    QualityOptions o;
    o.truth_views = with_truth ? &truth : nullptr;
    o.frame = quality_frame;
    o.dump_dir = quality_dump;
    if (!parse_codec(quality_codec, &o.codec))
      return Status::invalid_argument("--codec '" + quality_codec + "'");
    o.ingest.backproject.grazing = quality_grazing == "drop" ? BackprojectOptions::Grazing::kDrop
                                                             : BackprojectOptions::Grazing::kClamp;
    o.splat = quality_splat;
    if (quality_depth_error >= 0) {
      for (CaptureCamera& cc : cap.cameras) cc.camera.depth_error = quality_depth_error;
    }
    std::vector<QualityRow> rows;
    const auto t0 = Clock::now();
    HV_RETURN_IF_ERROR(leave_one_out(cap, o, dir + "/quality", &rows));
    // Leave-one-out rows under quality/CAMERA and their mean under quality/mean; truth
    // views under quality/truth/VIEW and quality/truth_mean. Objects under ROW/OBJECT.
    struct Mean {
      double psnr = 0, warp = 0, ssim = 0, warp_ssim = 0, own = 0, cover = 0, all = 0;
      double worst_object = 99, worst_coverage = 1;
      size_t rows = 0, see_through = 0;
    } loo, tv;
    for (const QualityRow& r : rows) {
      const std::string w = (r.truth_view ? "quality/truth/" : "quality/") + r.camera;
      report(w, "psnr_loo", r.psnr, "dB");
      report(w, "psnr_forward_warp", r.warp_psnr, "dB");
      report(w, "psnr_margin_over_warp", r.psnr - r.warp_psnr, "dB");
      report(w, "ssim_loo", r.ssim, "");
      report(w, "ssim_forward_warp", r.warp_ssim, "");
      report(w, "coverage_loo", 100 * r.coverage, "%");
      report(w, "coverage_seen", 100 * r.coverage_seen, "%");
      report(w, "coverage_forward_warp", 100 * r.warp_coverage, "%");
      report(w, "compared_px", static_cast<double>(r.compared_px), "px");
      report(w, "psnr_loo_all_covered", r.psnr_covered, "dB");
      if (!r.truth_view) {
        report(w, "psnr_own_samples", r.own_psnr, "dB");
        report(w, "psnr_all_cameras", r.all_psnr, "dB");
      }
      Mean& m = r.truth_view ? tv : loo;
      for (const ObjectQuality& q : r.objects) {
        const std::string ow = w + "/" + synth_object_name(q.id);
        report(ow, "psnr_loo", q.psnr, "dB");
        report(ow, "psnr_forward_warp", q.warp_psnr, "dB");
        report(ow, "ssim_loo", q.ssim, "");
        report(ow, "coverage_loo", 100 * q.coverage, "%");
        report(ow, "coverage_seen", 100 * q.coverage_seen, "%");
        report(ow, "compared_px", static_cast<double>(q.compared_px), "px");
        if (q.seen_px >= 100) m.worst_coverage = std::min(m.worst_coverage, q.coverage_seen);
        report(ow, "see_through_px", static_cast<double>(q.wrong_id_px), "px");
        if (q.compared_px >= 100) m.worst_object = std::min(m.worst_object, q.psnr);
        m.see_through += q.wrong_id_px;
      }
      m.all += r.all_psnr;
      m.psnr += r.psnr;
      m.warp += r.warp_psnr;
      m.ssim += r.ssim;
      m.warp_ssim += r.warp_ssim;
      m.own += r.own_psnr;
      m.cover += 100 * r.coverage;
      ++m.rows;
    }
    for (const Mean* mp : {&loo, &tv}) {
      const Mean& m = *mp;
      const char* name = mp == &loo ? "quality/mean" : "quality/truth_mean";
      if (m.rows == 0) continue;
      const double k = 1.0 / m.rows;
      report(name, "psnr_loo", m.psnr * k, "dB");
      report(name, "psnr_forward_warp", m.warp * k, "dB");
      report(name, "psnr_margin_over_warp", (m.psnr - m.warp) * k, "dB");
      report(name, "ssim_loo", m.ssim * k, "");
      report(name, "ssim_forward_warp", m.warp_ssim * k, "");
      report(name, "coverage_loo", m.cover * k, "%");
      if (mp == &loo) {
        report(name, "psnr_own_samples", m.own * k, "dB");
        report(name, "psnr_all_cameras", m.all * k, "dB");
      }
      if (m.worst_object < 99) {
        report(name, "worst_object_psnr", m.worst_object, "dB");
        report(name, "see_through_px", static_cast<double>(m.see_through), "px");
        report(name, "worst_object_coverage_seen", 100 * m.worst_coverage, "%");
      }
    }
    report("quality/mean", "seconds", since(t0), "s");
    return Status::ok();
  }

  // Start-up: the hv binary on commands that touch no image, no VDB and (but for info,
  // check and log) no store, beside /bin/true; then a tiny hv synth, which loads the
  // image plugin, for what that costs (docs/PERFORMANCE.md, "Start-up").
  Status startup() {
    const std::string hv = HV_BENCH_HV;
    const std::string small = dir + "/startup";
    std::filesystem::remove_all(small);
    std::vector<StartupFigure> figs;
    std::string err;
    if (!time_processes({{hv, "synth", small + "/capture", "--cameras", "1", "--width", "32",
                          "--height", "24", "--frames", "2"},
                         {hv, "ingest", small + "/capture/capture.toml", small + "/store"}},
                        1, &figs, &err)) {
      return Status::io_error(err);
    }
    figs.clear();
    if (!time_processes({{"/bin/true"},
                         {hv, "--version"},
                         {hv, "--help"},
                         {hv, "ops"},
                         {hv, "info", small + "/store"},
                         {hv, "check", small + "/store"},
                         {hv, "log", small + "/store"}},
                        21, &figs, &err)) {
      return Status::io_error(err);
    }
    std::filesystem::remove_all(small + "/capture");
    if (!time_processes({{hv, "synth", small + "/capture", "--cameras", "1", "--width", "32",
                          "--height", "24", "--frames", "2"}},
                        5, &figs, &err)) {
      return Status::io_error(err);
    }
    for (const StartupFigure& f : figs) {
      std::string name = f.command.substr(f.command.rfind('/', f.command.find(' ')) + 1);
      name = name.substr(0, name.find(' ', name.find(' ') + 1));  // "hv info", "true"
      report("startup/" + name, "median_ms", f.median_ms, "ms");
      report("startup/" + name, "min_ms", f.min_ms, "ms");
      report("startup/" + name, "max_rss", f.max_rss_mib, "MiB");
    }
    return Status::ok();
  }

  Status seq_write() {
    if (ingest_bytes == 0) HV_RETURN_IF_ERROR(ingest());
    const std::string path = dir + "/seq_write.bin";
    std::unique_ptr<WritableFile> f;
    HV_RETURN_IF_ERROR(Env::posix()->new_writable_file(path, false, &f));
    std::string chunk(1 << 20, 'x');
    for (size_t i = 0; i < chunk.size(); ++i) chunk[i] = static_cast<char>(i * 2654435761u >> 13);
    const auto t0 = Clock::now();
    for (uint64_t done = 0; done < ingest_bytes; done += chunk.size()) {
      HV_RETURN_IF_ERROR(f->append(std::string_view(chunk).substr(
          0, std::min<uint64_t>(chunk.size(), ingest_bytes - done))));
    }
    HV_RETURN_IF_ERROR(f->sync());
    const double s = since(t0);
    HV_RETURN_IF_ERROR(f->close());
    std::filesystem::remove(path);
    report("seq_write", "MB_per_s", ingest_bytes / s / 1e6, "MB/s");
    report("seq_write", "ingest_over_seq_write", ingest_bytes_per_s / (ingest_bytes / s), "x");
    return Status::ok();
  }

  Status open_store(size_t cache, std::unique_ptr<Store>* s) {
    if (!Store::exists(Env::posix(), store_path())) HV_RETURN_IF_ERROR(ingest());
    return Store::open(Env::posix(), store_path(), OpenMode::kReadOnly, cache, s);
  }

  void drop_page_cache() {
    for (const auto& e : std::filesystem::directory_iterator(store_path())) {
      const int fd = ::open(e.path().c_str(), O_RDONLY);
      if (fd < 0) continue;
      ::fdatasync(fd);
      ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
      ::close(fd);
    }
  }

  Status tile_read_cold() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(16 << 20, &s));
    const auto keys = s->tile_keys();
    // Peer: the same block bytes read plainly, page cache dropped the same way.
    drop_page_cache();
    uint64_t bytes = 0;
    auto t0 = Clock::now();
    std::map<uint64_t, std::unique_ptr<RandomAccessFile>> files;
    std::string buf;
    for (const TileKey& k : keys) {
      for (const TileBlock& b : s->tile_meta(k)->blocks) {
        auto& f = files[b.segment];
        if (!f) {
          char name[32];
          std::snprintf(name, sizeof(name), "/%06llu.hvseg",
                        static_cast<unsigned long long>(b.segment));
          HV_RETURN_IF_ERROR(Env::posix()->new_random_access_file(store_path() + name, &f));
        }
        HV_RETURN_IF_ERROR(f->read(b.offset, b.size, &buf));
        bytes += b.size;
      }
    }
    const double plain = since(t0);
    drop_page_cache();
    uint64_t surfels = 0;
    t0 = Clock::now();
    for (const TileKey& k : keys) {
      TileCache::Handle h;
      HV_RETURN_IF_ERROR(s->read_tile(k, &h));
      surfels += h.tile().surfels.size();
    }
    const double cold = since(t0);
    report("tile_read_cold", "surfels_per_s", surfels / cold / 1e6, "M/s");
    report("tile_read_cold", "tiles_per_s", keys.size() / cold, "tiles/s");
    report("tile_read_cold", "MB_per_s_compressed", bytes / cold / 1e6, "MB/s");
    report("tile_read_cold", "plain_read_MB_per_s", bytes / plain / 1e6, "MB/s");
    report("tile_read_cold", "plain_read_over_tile_read", cold / plain, "x");
    return Status::ok();
  }

  Status tile_read_hot() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{8} << 30, &s));
    const auto keys = s->tile_keys();
    uint64_t surfels = 0;
    for (const TileKey& k : keys) {
      TileCache::Handle h;
      HV_RETURN_IF_ERROR(s->read_tile(k, &h));
    }
    const auto t0 = Clock::now();
    for (const TileKey& k : keys) {
      TileCache::Handle h;
      HV_RETURN_IF_ERROR(s->read_tile(k, &h));
      surfels += h.tile().surfels.size();
    }
    const double hot = since(t0);
    report("tile_read_hot", "surfels_per_s", surfels / hot / 1e6, "M/s");
    report("tile_read_hot", "tiles_per_s", keys.size() / hot, "tiles/s");
    report("tile_read_hot", "cache_MiB", s->cache().usage() / 1048576.0, "MiB");
    return Status::ok();
  }

  Status slices(bool warm) {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(warm ? size_t{8} << 30 : size_t{32} << 20, &s));
    const StoreSummary sum = s->summary();
    const double fps = s->options().grid.fps;
    std::vector<SliceSample> out;  // reused across frames, as a render job's loop does
    auto pass = [&](uint64_t* samples, SliceStats* st) -> Status {
      for (int f : sum.frames) {
        out.clear();
        HV_RETURN_IF_ERROR(read_slice(*s, Hyperslice::time_range(f, f, fps), 0, &out, st));
        *samples += out.size();
      }
      return Status::ok();
    };
    uint64_t samples = 0;
    SliceStats st;
    if (warm)
      HV_RETURN_IF_ERROR(pass(&samples, &st));
    else
      drop_page_cache();
    samples = 0;
    st = SliceStats{};
    const auto t0 = Clock::now();
    for (int k = 0; k < (warm ? slice_passes : 1); ++k) HV_RETURN_IF_ERROR(pass(&samples, &st));
    const double secs = since(t0);
    const std::string w = warm ? "slice_warm" : "slice_cold";
    report(w, "frames", sum.frames.size(), "");
    report(w, "samples_per_s", samples / secs / 1e6, "M/s");
    const double frames_read = double(sum.frames.size()) * (warm ? slice_passes : 1);
    report(w, "tiles_read_per_frame", st.tiles_read / frames_read, "");
    report(w, "blocks_read_per_frame", st.blocks_read / frames_read, "");
    report(w, "tile_MB_read_per_s", st.bytes_read / secs / 1e6, "MB/s");
    if (warm) {
      // Peer: a memcpy of the decoded samples of the blocks each frame's slice meets (the
      // bytes it scans in the cache) into one reused buffer: the floor for a warm slice.
      std::vector<uint64_t> frame_bytes;
      for (int f : sum.frames) {
        const Hyperslice h = Hyperslice::time_range(f, f, fps);
        uint64_t bytes = 0;
        for (const TileKey& k : s->tile_keys()) {
          if (!h.intersects(s->tile_meta(k)->bounds)) continue;
          for (const TileBlock& b : s->tile_meta(k)->blocks) {
            if (h.intersects(b.bounds)) bytes += uint64_t{b.count} * sizeof(Hypersurfel);
          }
        }
        frame_bytes.push_back(bytes);
      }
      const uint64_t largest =
          frame_bytes.empty() ? 0 : *std::max_element(frame_bytes.begin(), frame_bytes.end());
      std::vector<char> from(largest, 1),
          to(largest, 0);  // both written once: no page faults timed
      uint64_t copied = 0;
      const auto t1 = Clock::now();
      for (int k = 0; k < slice_passes; ++k) {  // as many passes as the slice's
        for (uint64_t bytes : frame_bytes) {
          std::memcpy(to.data(), from.data(), bytes);
          copied += bytes;
        }
      }
      const double copy = since(t1);
      if (largest > 0 && to[largest / 2] != 1)
        return Status::corruption("slice_warm: the memcpy peer copied nothing");
      report(w, "memcpy_same_decoded_bytes_MB_per_s", copied / copy / 1e6, "MB/s");
      report(w, "slice_time_over_memcpy_time", secs / copy, "x");
    }
    if (!warm) {
      // Peer: a plain read of the same bytes (the blocks the slices read), page cache
      // dropped the same way.
      drop_page_cache();
      std::map<uint64_t, std::unique_ptr<RandomAccessFile>> files;
      std::string buf;
      uint64_t plain_bytes = 0;
      const auto t1 = Clock::now();
      for (int f : sum.frames) {
        const Hyperslice h = Hyperslice::time_range(f, f, fps);
        for (const TileKey& k : s->tile_keys()) {
          if (!h.intersects(s->tile_meta(k)->bounds)) continue;
          for (const TileBlock& b : s->tile_meta(k)->blocks) {
            if (!h.intersects(b.bounds)) continue;
            plain_bytes += b.size;
            auto& fh = files[b.segment];
            if (!fh) {
              char name[32];
              std::snprintf(name, sizeof(name), "/%06llu.hvseg",
                            static_cast<unsigned long long>(b.segment));
              HV_RETURN_IF_ERROR(Env::posix()->new_random_access_file(store_path() + name, &fh));
            }
            HV_RETURN_IF_ERROR(fh->read(b.offset, b.size, &buf));
          }
        }
      }
      const double plain = since(t1);
      if (plain_bytes != st.bytes_read) {
        return Status::corruption("slice_cold: the peer read " + std::to_string(plain_bytes) +
                                  " bytes, the slices " + std::to_string(st.bytes_read));
      }
      report(w, "plain_read_same_bytes_MB_per_s", plain_bytes / plain / 1e6, "MB/s");
      report(w, "slice_time_over_plain_read_time", secs / plain, "x");
    }
    return Status::ok();
  }

  // The splat workloads' rows for one view: the nearest-point forward warp of the same
  // samples, in the same run (render/point_warp.h: a projection and a depth test a
  // sample, one thread; the floor for any splatter; best of warp_reps), then splat_render
  // at each of --threads, plain and with the view weighting and free-space rule of
  // render.splat's view_dependent default (the capture cameras' centres, render/splat.h),
  // the best of `reps` renders each, after one untimed render that faults the scratch's
  // pages in, as a job's frames after its first find them. With `depth_error` (by rig
  // camera, the capture's) a third row adds it to the view weighting, as a job does.
  void splat_rows(const std::string& name, const std::vector<SliceSample>& in, const Camera& cam,
                  const std::vector<Camera>& rig, int warp_reps, int reps, SplatScratch* scratch,
                  const std::vector<double>& depth_error = {}) {
    double warp_s = 1e30;
    for (int rep = 0; rep < warp_reps; ++rep) {
      PointWarp pw;
      const auto t0 = Clock::now();
      forward_warp(in, cam, &pw);
      warp_s = std::min(warp_s, since(t0));
    }
    report(name + "/warp_floor", "seconds", warp_s, "s");
    report(name + "/warp_floor", "splats_per_s", in.size() / warp_s / 1e6, "M/s");
    {
      Image img;
      splat_render(in, cam, SplatOptions{}, &img, nullptr, scratch);
    }
    for (int t : threads) {
      for (int variant = 0; variant < (depth_error.empty() ? 2 : 3); ++variant) {
        const bool weighted = variant > 0;
        SplatOptions so;
        so.threads = t;
        so.surface_radius = quality_splat.surface_radius;
        if (weighted) {
          for (const Camera& c : rig) so.camera_centres.push_back(c.centre());
        }
        if (variant == 2) so.depth_error = depth_error;
        SplatStats best;
        for (int rep = 0; rep < reps; ++rep) {
          Image img;
          SplatStats st;
          splat_render(in, cam, so, &img, &st, scratch);
          if (rep == 0 || st.seconds < best.seconds) best = st;
        }
        const std::string w = name + "/t" + std::to_string(t) +
                              (variant == 2 ? "/view_weighted_depth_error"
                               : weighted   ? "/view_weighted"
                                            : "");
        report(w, "seconds", best.seconds, "s");
        report(w, "splats_per_s", in.size() / best.seconds / 1e6, "M/s");
        report(w, "fragments_per_splat", double(best.fragments) / in.size(), "");
        report(w, "core_seconds_over_warp_floor", best.seconds * t / warp_s, "x");
      }
    }
  }

  Status splat() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{1} << 30, &s));
    std::vector<SliceSample> all;
    const StoreSummary sum = s->summary();
    HV_RETURN_IF_ERROR(read_slice(
        *s,
        Hyperslice::time_range(*sum.frames.begin(), *sum.frames.rbegin(), s->options().grid.fps), 0,
        &all, nullptr));
    const Camera cam = pinhole(1024, 768, 60,
                               look_at(0, Eigen::Vector3d(1.5, 1.8, 2.2), Eigen::Vector3d(0, 1, -1),
                                       Eigen::Vector3d(0, 1, 0)));
    SplatScratch scratch;  // kept from render to render, as a render job keeps it
    for (size_t n : {size_t{1000000}, size_t{10000000}}) {
      std::vector<SliceSample> in(n);
      for (size_t i = 0; i < n; ++i) {
        in[i] = all[i % all.size()];
        in[i].position[0] += 0.0007f * static_cast<float>(i / all.size());  // copies side by side
      }
      splat_rows("splat/" + std::to_string(n / 1000000) + "M", in, cam, s->rig(), 2, 1, &scratch);
    }
    return Status::ok();
  }

  // Editing: move a spatial block holding 10 % and 50 % of the samples (x below a
  // quantile), on a fresh copy of the ingested store each time; against re-ingesting the
  // footage in the same run.
  Status edit() {
    if (!Store::exists(Env::posix(), store_path())) HV_RETURN_IF_ERROR(ingest());
    std::vector<float> xs;
    uint64_t store_bytes = 0;
    {
      std::unique_ptr<Store> s;
      HV_RETURN_IF_ERROR(open_store(64 << 20, &s));
      store_bytes = s->summary().bytes_on_disk;
      for (const TileKey& k : s->tile_keys()) {
        TileCache::Handle h;
        HV_RETURN_IF_ERROR(s->read_tile(k, &h));
        for (const Hypersurfel& x : h.tile().surfels) xs.push_back(x.position[0]);
      }
    }
    std::sort(xs.begin(), xs.end());
    const std::string work = dir + "/edit-store";
    for (double fraction : {0.1, 0.5}) {
      std::filesystem::remove_all(work);
      std::filesystem::copy(store_path(), work, std::filesystem::copy_options::recursive);
      std::unique_ptr<Store> s;
      HV_RETURN_IF_ERROR(Store::open(Env::posix(), work, OpenMode::kWriter, 256 << 20, &s));
      const float x_max = xs[static_cast<size_t>(fraction * (xs.size() - 1))];
      const BoxRegion block(Eigen::Vector3d(-1e9, -1e9, -1e9), Eigen::Vector3d(x_max, 1e9, 1e9), 0,
                            1 << 27, s->options().grid.fps);
      const auto t_sel = Clock::now();
      SelectStats ss;
      HV_RETURN_IF_ERROR(apply_selection(s.get(), "block", block, SelectMode::kReplace, &ss));
      const double select_s = since(t_sel);
      EditOptions o;
      o.map.b = Eigen::Vector4d(0.3, 0, 0.1, 0);
      EditStats st;
      const auto t0 = Clock::now();
      HV_RETURN_IF_ERROR(edit_selection(s.get(), "block", EditAction::kTransform, o, &st));
      const double secs = since(t0);
      const std::string w = "edit/" + std::to_string(static_cast<int>(fraction * 100)) + "pct";
      const double selection_bytes = store_bytes * static_cast<double>(st.selected) / xs.size();
      report(w, "selected_samples", static_cast<double>(st.selected), "");
      report(w, "select_seconds", select_s, "s");
      report(w, "transform_seconds", secs, "s");
      report(w, "moved_samples_per_s", st.selected / secs / 1e6, "M/s");
      report(w, "bytes_written_per_selection_byte", st.bytes_written / selection_bytes, "x");
      report(w, "tiles_rewritten", static_cast<double>(st.tiles_rewritten), "");
    }
    std::filesystem::remove_all(work);
    // Re-ingesting the same footage, 2 threads, as the peer figure.
    Capture cap;
    HV_RETURN_IF_ERROR(ensure_capture(&cap));
    const std::string again = dir + "/edit-reingest";
    std::filesystem::remove_all(again);
    std::unique_ptr<Store> store;
    StoreOptions so;
    so.grid.fps = cap.fps;
    HV_RETURN_IF_ERROR(Store::create(Env::posix(), again, so, 1 << 20, &store));
    IngestOptions opt;
    opt.threads = 2;
    IngestReport r;
    HV_RETURN_IF_ERROR(ingest_capture(cap, store.get(), opt, &r));
    report("edit/reingest", "seconds", r.seconds, "s");
    report("edit/reingest", "samples_per_s", r.surfels_written / r.seconds / 1e6, "M/s");
    std::filesystem::remove_all(again);
    return Status::ok();
  }

  // Compositing (ops/media.h) and shadows (render/shadow.h), on a fresh copy of the store.
  Status composite() {
    if (!Store::exists(Env::posix(), store_path())) HV_RETURN_IF_ERROR(ingest());
    const std::string work = dir + "/composite-store";
    std::filesystem::remove_all(work);
    std::filesystem::copy(store_path(), work, std::filesystem::copy_options::recursive);
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(Store::open(Env::posix(), work, OpenMode::kWriter, 256 << 20, &s));
    auto pattern = [](int w, int h, int seed) {
      auto img = std::make_shared<RgbImage>();
      img->width = w;
      img->height = h;
      img->rgb.resize(3 * static_cast<size_t>(w) * h);
      for (size_t i = 0; i < img->rgb.size(); ++i)
        img->rgb[i] = static_cast<uint8_t>((i * 7 + seed * 13) ^ (i >> 9));
      return img;
    };
    struct Case {
      const char* name;
      int w, h, frames;
      double width_m, spacing_m;
      bool video;
    } cases[] = {{"composite/image", 1024, 768, 24, 2.0, 0.002, false},
                 {"composite/video", 320, 240, 100, 1.0, 0.003125, true}};
    for (const Case& c : cases) {
      MediaQuad q;
      MediaQuad::from_centre(Eigen::Vector3d(0, 1.5, -2.9), Eigen::Vector3d(0, 0, 1),
                             Eigen::Vector3d(0, 1, 0), c.width_m, c.width_m * c.h / c.w, &q);
      MediaQuadOptions mo;
      mo.spacing_m = c.spacing_m;
      mo.first_frame = 0;
      mo.last_frame = c.frames - 1;
      const auto still = pattern(c.w, c.h, 0);
      double decode_s = 0;  // making the video's frames is not compositing: timed apart
      auto image_at = [&](int f, std::shared_ptr<const RgbImage>* out) {
        const auto t = Clock::now();
        *out = c.video ? pattern(c.w, c.h, f) : still;
        decode_s += since(t);
        return Status::ok();
      };
      MediaQuadStats st;
      const auto t0 = Clock::now();
      HV_RETURN_IF_ERROR(insert_media_quad(s.get(), q, mo, image_at, EditOptions{}, &st));
      const double secs = since(t0) - decode_s;
      report(c.name, "samples", static_cast<double>(st.samples), "");
      report(c.name, "seconds", secs, "s");
      report(c.name, "samples_per_s", st.samples / secs / 1e6, "M/s");
    }
    // A textured UV sphere of 0.3 m radius and 100,352 triangles (224 x 224 x 2), 24 frames.
    {
      TriangleMesh mesh;
      const int n = 224;
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j <= n; ++j) {
          const double th = M_PI * i / n, ph = 2 * M_PI * j / n;
          mesh.vertices.emplace_back(0.8 + 0.3 * std::sin(th) * std::cos(ph),
                                     0.3 + 0.3 * std::cos(th),
                                     -1.5 + 0.3 * std::sin(th) * std::sin(ph));
        }
      }
      auto at = [&](int i, int j) { return static_cast<uint32_t>(i * (n + 1) + j); };
      auto uv = [&](int i, int j) {
        return Eigen::Vector2d(static_cast<double>(j) / n, 1 - static_cast<double>(i) / n);
      };
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
          mesh.uv.push_back({uv(i, j), uv(i + 1, j), uv(i + 1, j + 1)});
          mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
          mesh.uv.push_back({uv(i, j), uv(i + 1, j + 1), uv(i, j + 1)});
        }
      }
      const auto texture = pattern(1024, 512, 3);
      MediaQuadOptions mo;
      mo.spacing_m = 0.003;
      mo.first_frame = 0;
      mo.last_frame = 23;
      const uint8_t grey[3] = {200, 200, 200};
      MediaMeshStats st;
      const auto t0 = Clock::now();
      HV_RETURN_IF_ERROR(
          insert_media_mesh(s.get(), mesh, grey, texture.get(), mo, EditOptions{}, &st));
      const double secs = since(t0);
      report("composite/mesh", "triangles", static_cast<double>(mesh.triangles.size()), "");
      report("composite/mesh", "samples", static_cast<double>(st.samples), "");
      report("composite/mesh", "seconds", secs, "s");
      report("composite/mesh", "samples_per_s", st.samples / secs / 1e6, "M/s");
    }
    // A frame with both quads and the sphere, rendered with and without shadows.
    std::vector<SliceSample> frame;
    HV_RETURN_IF_ERROR(
        read_slice(*s, Hyperslice::time_range(12, 12, s->options().grid.fps), 0, &frame, nullptr));
    const Camera cam = pinhole(1024, 768, 60,
                               look_at(0, Eigen::Vector3d(1.5, 1.8, 2.2), Eigen::Vector3d(0, 1, -1),
                                       Eigen::Vector3d(0, 1, 0)));
    for (int t : threads) {
      SplatOptions so;
      so.threads = t;
      so.surface_radius = quality_splat.surface_radius;
      so.keep_nearest_depth = true;
      Image img;
      SplatStats st;
      const auto t0 = Clock::now();
      splat_render(frame, cam, so, &img, &st);
      const double plain = since(t0);
      ShadowLight light;
      light.direction = Eigen::Vector3d(0.3, -1, -0.4);
      ShadowOptions sh;
      sh.map_size = 2048;
      const auto t1 = Clock::now();
      apply_shadows(frame, cam, light, sh, so, &img);
      const double shadow = since(t1);
      const std::string w = "composite/render/t" + std::to_string(t);
      report(w, "splats", static_cast<double>(frame.size()), "");
      report(w, "frame_seconds", plain, "s");
      report(w, "shadow_seconds", shadow, "s");
      report(w, "with_shadows_x", (plain + shadow) / plain, "x");
    }
    s.reset();
    std::filesystem::remove_all(work);
    return Status::ok();
  }

  // A render.splat job of the default orbit over every frame of `store` (PNGs only):
  // job file PREFIX-job.toml, frames PREFIX-out/, a fresh journal PREFIX-job.journal.
  Status run_orbit_render(const std::string& store, int width, int height,
                          const std::string& prefix, RunOptions ro, RunReport* rr) {
    const std::string job = prefix + "-job.toml";
    {
      std::ofstream f(job);
      f << "[job]\nstore = \"" << store
        << "\"\n\n[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\n"
        << "camera = \"orbit\"\nwidth = " << width << "\nheight = " << height
        << "\nexr = false\noutput = \"" << prefix << "-out/f-{frame:04}\"\n";
    }
    Job j;
    HV_RETURN_IF_ERROR(parse_job(job, {}, &j));
    ro.journal = prefix + "-job.journal";
    std::filesystem::remove(ro.journal);
    return run_job(j, ro, rr);
  }

  Status render_sequence() {
    SynthOptions o;
    o.cameras = 2;
    o.frames = 120;
    Capture cap;
    const std::string cdir = dir + "/seq-capture";
    if (std::filesystem::exists(cdir + "/capture.toml")) {
      HV_RETURN_IF_ERROR(load_capture(cdir + "/capture.toml", &cap));
    } else {
      HV_RETURN_IF_ERROR(synthesise(o, cdir, &cap));
    }
    const std::string sdir = dir + "/seq-store";
    if (!Store::exists(Env::posix(), sdir)) {
      std::unique_ptr<Store> st;
      StoreOptions so;
      so.grid.fps = cap.fps;
      HV_RETURN_IF_ERROR(Store::create(Env::posix(), sdir, so, 1 << 20, &st));
      IngestReport r;
      HV_RETURN_IF_ERROR(ingest_capture(cap, st.get(), IngestOptions{}, &r));
    }
    RunOptions ro;
    ro.mem_bytes = size_t{48} << 20;
    RunReport rr;
    HV_RETURN_IF_ERROR(run_orbit_render(sdir, 320, 240, dir + "/seq", ro, &rr));
    std::unique_ptr<Store> st;
    HV_RETURN_IF_ERROR(Store::open(Env::posix(), sdir, OpenMode::kReadOnly, 1 << 20, &st));
    report("render_sequence", "frames", rr.units_done, "");
    report("render_sequence", "frames_per_s", rr.units_done / rr.seconds, "fps");
    report("render_sequence", "mem_MiB", ro.mem_bytes / 1048576.0, "MiB");
    report("render_sequence", "store_MiB", st->summary().bytes_on_disk / 1048576.0, "MiB");
    report("render_sequence", "units_in_flight", rr.units_in_flight, "");
    report("render_sequence", "peak_rss_MiB", rr.peak_rss_bytes / 1048576.0, "MiB");
    return Status::ok();
  }

  // The heap an open reader holds (glibc's count of bytes in use, so pages freed and
  // reused do not hide it), over the blocks and the tile bytes they index: the index's
  // share of the store (issue 12 asks at most 1 %).
  Status open_memory(const std::string& w, const std::string& path) {
    const struct mallinfo2 before = mallinfo2();
    std::unique_ptr<Store> st;
    HV_RETURN_IF_ERROR(Store::open(Env::posix(), path, OpenMode::kReadOnly, size_t{16} << 20, &st));
    const struct mallinfo2 after = mallinfo2();
    const double held = static_cast<double>(after.uordblks + after.hblkhd) -
                        static_cast<double>(before.uordblks + before.hblkhd);
    uint64_t blocks = 0, tile_bytes = 0, coded = 0;
    for (const TileKey& k : st->tile_keys()) {
      const TileMeta* m = st->tile_meta(k);
      blocks += m->blocks.size();
      tile_bytes += m->bytes;
      coded += m->blocks.coded_bytes();
    }
    report(w, "tiles", static_cast<double>(st->tile_keys().size()), "");
    report(w, "blocks", static_cast<double>(blocks), "");
    report(w, "tile_bytes_per_block",
           static_cast<double>(tile_bytes) / std::max<uint64_t>(1, blocks), "B");
    report(w, "index_coded_bytes_per_block",
           static_cast<double>(coded) / std::max<uint64_t>(1, blocks), "B");
    report(w, "read_heap_MiB_held", held / 1048576.0, "MiB");
    report(w, "read_heap_bytes_per_block", held / std::max<uint64_t>(1, blocks), "B");
    report(w, "read_heap_share_of_tile_bytes", 100.0 * held / std::max<uint64_t>(1, tile_bytes),
           "%");
    return Status::ok();
  }

  // Opening a long store: 1,000 and 10,000 frames written as ingest writes them (50 tiles
  // an 8-frame slab, a block a frame, a commit a slab; 8 small samples a block), then the
  // time of opening it to read and to write, the memory a reader holds, and the
  // manifest's bytes.
  Status store_open() {
    if (!measured_store.empty()) return open_memory("store_open/store", measured_store);
    for (int frames : {1000, 10000}) {
      const std::string path = dir + "/open-" + std::to_string(frames);
      if (!Store::exists(Env::posix(), path)) {
        std::filesystem::remove_all(path);
        std::unique_ptr<Store> st;
        StoreOptions so;
        HV_RETURN_IF_ERROR(Store::create(Env::posix(), path, so, size_t{64} << 20, &st));
        const Grid& g = so.grid;
        for (int slab = 0; slab * g.cell_frames < frames; ++slab) {
          HV_RETURN_IF_ERROR(st->begin_txn("bench", "{}"));
          for (int x = 0; x < 50; ++x) {
            const TileKey key{x, 0, 0, slab};
            for (int i = 0; i < g.cell_frames; ++i) {
              std::vector<Hypersurfel> b(8);
              for (int k = 0; k < 8; ++k) {
                b[k].position[0] = static_cast<float>((x + 0.1 * k + 0.05) * g.cell_size);
                b[k].position[1] = b[k].position[2] = 0.1f;
                b[k].t = static_cast<float>((slab * g.cell_frames + i) / g.fps);
                b[k].id = (static_cast<uint64_t>(slab * g.cell_frames + i) << 32) | (x * 8 + k);
              }
              HV_RETURN_IF_ERROR(
                  st->append_block(encode_tile_block(g, so.codec, 1, key, b.data(), b.size())));
            }
          }
          HV_RETURN_IF_ERROR(st->commit_txn());
        }
      }
      const std::string w = "store_open/" + std::to_string(frames);
      uint64_t bytes = 0, manifest_bytes = 0;
      for (const auto& e : std::filesystem::directory_iterator(path)) {
        bytes += e.file_size();
        if (e.path().filename().string().rfind("MANIFEST", 0) == 0) manifest_bytes += e.file_size();
      }
      for (OpenMode mode : {OpenMode::kReadOnly, OpenMode::kWriter}) {
        std::unique_ptr<Store> st;
        const auto t0 = Clock::now();
        HV_RETURN_IF_ERROR(Store::open(Env::posix(), path, mode, size_t{16} << 20, &st));
        report(w, std::string(mode == OpenMode::kReadOnly ? "read" : "writer") + "_open_ms",
               1e3 * since(t0), "ms");
      }
      HV_RETURN_IF_ERROR(open_memory(w, path));
      report(w, "store_MiB", bytes / 1048576.0, "MiB");
      report(w, "manifest_MiB", manifest_bytes / 1048576.0, "MiB");
    }
    return Status::ok();
  }

  // Cost growth over sequence length: ingest, a full-sequence render and a windowed cut
  // of synthetic captures of 25, 200 and 1,600 frames (2 x 160x120; the figure walks out
  // of the room after about 8 s, the room stays), and time(8N) / time(N) for N = 25 and
  // 200. The cut runs at 25 and 200 frames only: its ROI is the box the figure walks
  // through, so its nodes grow faster than its frames; windowed_cut_us_per_node divides
  // that out. Linear cost gives 8 (1 per node); a step that rereads or rescans what came
  // before gives more.
  Status growth() {
    const int sizes[] = {25, 200, 1600};
    std::map<std::string, std::map<int, double>> secs;
    for (int frames : sizes) {
      SynthOptions o;
      o.cameras = 2;
      o.width = 160;
      o.height = 120;
      o.frames = frames;
      const std::string base = dir + "/growth-" + std::to_string(frames);
      Capture cap;
      if (std::filesystem::exists(base + "/capture/capture.toml")) {
        HV_RETURN_IF_ERROR(load_capture(base + "/capture/capture.toml", &cap));
      } else {
        HV_RETURN_IF_ERROR(synthesise(o, base + "/capture", &cap));
      }
      const std::string sdir = base + "/store";
      std::filesystem::remove_all(sdir);
      {
        std::unique_ptr<Store> st;
        StoreOptions so;
        so.grid.fps = cap.fps;
        HV_RETURN_IF_ERROR(Store::create(Env::posix(), sdir, so, size_t{64} << 20, &st));
        IngestOptions io;
        io.mem_bytes = size_t{256} << 20;
        IngestReport r;
        const auto t0 = Clock::now();
        HV_RETURN_IF_ERROR(ingest_capture(cap, st.get(), io, &r));
        secs["ingest"][frames] = since(t0);
      }
      RunOptions ro;
      ro.mem_bytes = size_t{64} << 20;
      RunReport rr;
      HV_RETURN_IF_ERROR(run_orbit_render(sdir, 160, 120, base + "/render", ro, &rr));
      secs["render"][frames] = rr.seconds;
      std::filesystem::remove_all(base + "/render-out");
      if (frames <= 200) {
        std::unique_ptr<Store> st;
        HV_RETURN_IF_ERROR(
            Store::open(Env::posix(), sdir, OpenMode::kReadOnly, size_t{16} << 20, &st));
        CutCase c;
        HV_RETURN_IF_ERROR(make_case(*st, "growth", frames, false, &c));
        c.options.max_graph_bytes = size_t{64} << 20;
        std::vector<uint64_t> sel;
        GraphCutStats gs;
        const auto t0 = Clock::now();
        HV_RETURN_IF_ERROR(
            graphcut_select(*st, *c.roi, *c.object, *c.background, c.options, &sel, &gs));
        const double cut_s = since(t0);
        secs["windowed_cut"][frames] = cut_s;
        secs["windowed_cut_us_per_node"][frames] = 1e6 * cut_s / std::max<double>(1, gs.nodes);
        report("growth/" + std::to_string(frames), "windowed_cut_nodes", gs.nodes, "");
        report("growth/" + std::to_string(frames), "windowed_cut_windows", gs.windows, "");
      }
      for (const auto& [step, by] : secs) {
        if (!by.count(frames)) continue;
        const bool per_node = step.find("per_node") != std::string::npos;
        report("growth/" + std::to_string(frames), per_node ? step : step + "_seconds",
               by.at(frames), per_node ? "us" : "s");
      }
    }
    for (const auto& [step, by] : secs) {
      for (int n : {25, 200}) {
        if (by.count(n) && by.count(8 * n)) {
          report("growth/" + step, "time_" + std::to_string(8 * n) + "_over_" + std::to_string(n),
                 by.at(8 * n) / by.at(n), "x");
        }
      }
    }
    return Status::ok();
  }

  // A graph-cut case on the bench capture: strokes placed from ground truth where a user
  // would paint them; the ROI a box around the figure, or the whole room.
  struct CutCase {
    std::string name;
    int frames;
    bool whole_room;
    std::unique_ptr<BoxRegion> roi;
    std::unique_ptr<SphereRegion> object, background;
    GraphCutOptions options;
  };
  Status make_case(const Store& s, const std::string& name, int frames, bool whole_room,
                   CutCase* c) {
    const double fps = s.options().grid.fps;
    c->name = name;
    c->frames = frames;
    std::vector<BrushDab> object, background;
    Eigen::Vector3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
    for (int f = 0; f < frames; ++f) {
      std::vector<Hypersurfel> fs;
      HV_RETURN_IF_ERROR(read_slice_surfels(s, Hyperslice::time_range(f, f, fps), &fs, nullptr));
      std::map<int, std::pair<Eigen::Vector3d, int>> bins;  // the figure in 10 cm slices of height
      for (const Hypersurfel& h : fs) {
        if (h.label != kSynthFigure) continue;
        const Eigen::Vector3d p(h.position[0], h.position[1], h.position[2]);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
        auto& b =
            bins.try_emplace(static_cast<int>(std::floor(p.y() / 0.1)), Eigen::Vector3d::Zero(), 0)
                .first->second;
        b.first += p;
        ++b.second;
      }
      // Object: head to feet on the first and last frames, as a user paints it.
      for (const auto& [k, b] : bins) {
        if (b.second < 20) continue;
        if (f == 0 || f == frames - 1) object.push_back(BrushDab{b.first / b.second, f});
      }
      if (f == frames / 2) {
        // Background: every 0.5 m cell of the room that holds 50 samples of it, a dab at
        // the cell's centroid (the bench measures speed over big ROIs; this keeps its IoU
        // meaningful there too).
        std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3d, int>> cells;
        for (const Hypersurfel& h : fs) {
          if (h.label == kSynthFigure) continue;
          const Eigen::Vector3d p(h.position[0], h.position[1], h.position[2]);
          auto key = std::make_tuple(int(std::floor(p.x() / 0.5)), int(std::floor(p.y() / 0.5)),
                                     int(std::floor(p.z() / 0.5)));
          auto& b = cells.try_emplace(key, Eigen::Vector3d::Zero(), 0).first->second;
          b.first += p;
          ++b.second;
        }
        for (const auto& [k, b] : cells) {
          if (b.second >= 50) background.push_back(BrushDab{b.first / b.second, f});
        }
      }
    }
    if (whole_room) {
      lo = Eigen::Vector3d(-10, -10, -10);
      hi = Eigen::Vector3d(10, 10, 10);
    } else {
      lo -= Eigen::Vector3d::Constant(0.2);
      hi += Eigen::Vector3d::Constant(0.2);
    }
    c->options.first_frame = 0;
    c->options.last_frame = frames - 1;
    c->roi = std::make_unique<BoxRegion>(lo, hi, 0, frames - 1, fps);
    c->object = std::make_unique<SphereRegion>(object, 0.06, fps);
    c->background = std::make_unique<SphereRegion>(background, 0.1, fps);
    return Status::ok();
  }
  // FNV-1a over the sorted ids: equal selections, equal digests.
  static uint64_t ids_digest(std::vector<uint64_t> ids) {
    std::sort(ids.begin(), ids.end());
    uint64_t h = 1469598103934665603ull;
    for (uint64_t id : ids) h = (h ^ id) * 1099511628211ull;
    return h;
  }
  // IoU of `ids` against the figure's samples in the case's ROI.
  Status case_iou(const Store& s, const CutCase& c, std::vector<uint64_t> ids, double* iou) {
    std::sort(ids.begin(), ids.end());
    uint64_t inter = 0, uni = 0;
    for (int f = 0; f < c.frames; ++f) {
      std::vector<Hypersurfel> fs;
      HV_RETURN_IF_ERROR(
          read_slice_surfels(s, Hyperslice::time_range(f, f, s.options().grid.fps), &fs, nullptr));
      for (const Hypersurfel& h : fs) {
        if (!c.roi->contains(h)) continue;
        const bool truth = h.label == kSynthFigure,
                   got = std::binary_search(ids.begin(), ids.end(), sample_id(h));
        inter += truth && got;
        uni += truth || got;
      }
    }
    *iou = uni ? double(inter) / uni : 0;
    return Status::ok();
  }

  Status graph() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{2} << 30, &s));
    struct Spec {
      const char* name;
      int frames;
      bool whole_room;
    } specs[] = {{"100k", 4, false}, {"1M", 4, true}, {"5M", 16, true}};
    for (const Spec& sp : specs) {
      if (std::find(graph_cases.begin(), graph_cases.end(), sp.name) == graph_cases.end()) continue;
      CutCase c;
      HV_RETURN_IF_ERROR(make_case(*s, sp.name, sp.frames, sp.whole_room, &c));
      const std::string w = "graph/" + c.name;
      std::vector<uint64_t> sel;
      for (int t : threads) {
        GraphCutStats st;
        Status r;
        tbb::task_arena(t).execute([&] {
          r = graphcut_select(*s, *c.roi, *c.object, *c.background, c.options, &sel, &st);
        });
        HV_RETURN_IF_ERROR(r);
        const std::string tt = "_t" + std::to_string(t);
        if (t == threads.front()) {
          report(w, "nodes", st.nodes, "");
          report(w, "arcs", st.intra_arcs + st.inter_arcs, "");
          report(w, "graph_bytes_MiB", st.max_window_bytes / 1048576.0, "MiB");
        }
        report(w, "graph_build_s" + tt, st.build_seconds, "s");
        report(w, "graph_solve_s" + tt, st.solve_seconds, "s");
      }
      double iou = 0;
      HV_RETURN_IF_ERROR(case_iou(*s, c, sel, &iou));
      report(w, "iou", iou, "");
      report(w, "selected", sel.size(), "");
      report(w, "selection_digest", ids_digest(sel) % 1000000,
             "");  // the same labels give the same digest
      if (sp.frames > 4) continue;
      // Refinement (Fig. 6): the first frame's object stroke and the background first, the
      // last frame's object stroke added.
      std::vector<BrushDab> o1, b1 = c.background->dabs();
      for (const BrushDab& d : c.object->dabs())
        if (!d.frame) o1.push_back(d);
      const double fps = s->options().grid.fps;
      std::unique_ptr<GraphCutSession> session;
      HV_RETURN_IF_ERROR(GraphCutSession::start(
          *s, *c.roi, SphereRegion(o1, c.object->radius(), fps),
          SphereRegion(b1, c.background->radius(), fps), c.options, &session));
      const GraphCutStats first = session->stats();
      HV_RETURN_IF_ERROR(session->refine(*c.object, *c.background));  // all the strokes
      report(w, "first_cut_s", first.build_seconds + first.solve_seconds, "s");
      report(w, "refine_s", session->stats().build_seconds + session->stats().solve_seconds, "s");
    }
    report("graph", "peak_rss_MiB", peak_rss_bytes() / 1048576.0, "MiB");
    return Status::ok();
  }

  // The figure's box over 16 frames under a 192 MiB graph budget and a 16 MiB tile cache,
  // then the same cut in one window (run it alone: the peak RSS is the windowed cut's).
  Status graph_windowed() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{16} << 20, &s));
    CutCase c;
    HV_RETURN_IF_ERROR(make_case(*s, "box16", 16, false, &c));
    c.options.max_graph_bytes = size_t{192} << 20;
    std::vector<uint64_t> sel, whole;
    GraphCutStats st, sw;
    auto t0 = Clock::now();
    HV_RETURN_IF_ERROR(graphcut_select(*s, *c.roi, *c.object, *c.background, c.options, &sel, &st));
    const double secs = since(t0);
    const size_t peak = peak_rss_bytes();
    c.options.max_graph_bytes = 0;
    t0 = Clock::now();
    HV_RETURN_IF_ERROR(
        graphcut_select(*s, *c.roi, *c.object, *c.background, c.options, &whole, &sw));
    const double whole_secs = since(t0);
    double iou = 0, whole_iou = 0;
    HV_RETURN_IF_ERROR(case_iou(*s, c, sel, &iou));
    HV_RETURN_IF_ERROR(case_iou(*s, c, whole, &whole_iou));
    const std::string w = "graph_windowed/box16";
    report(w, "nodes", st.nodes, "");
    report(w, "windows", st.windows, "");
    report(w, "max_window_nodes", st.max_window_nodes, "");
    report(w, "max_window_MiB", st.max_window_bytes / 1048576.0, "MiB");
    report(w, "graph_budget_MiB", 192, "MiB");
    report(w, "seconds", secs, "s");
    report(w, "iou", iou, "");
    report(w, "peak_rss_MiB", peak / 1048576.0, "MiB");
    report(w, "whole_graph_MiB", sw.max_window_bytes / 1048576.0, "MiB");
    report(w, "whole_seconds", whole_secs, "s");
    report(w, "whole_iou", whole_iou, "");
    return Status::ok();
  }

  // A 9-nearest query of every sample on `threads` threads, plain (r2 = 0) or within
  // squared distance r2 (knn_within); the points found, the seconds into *secs.
  static uint64_t knn9_queries(const SurfelKdTree& tree, const std::vector<Hypersurfel>& fs,
                               int threads, float r2, double* secs) {
    std::atomic<uint64_t> found{0};
    const auto t0 = Clock::now();
    tbb::task_arena(threads).execute([&] {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, fs.size(), 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          uint32_t idx[9];
                          float d2[9];
                          uint64_t n = 0;
                          for (size_t i = r.begin(); i != r.end(); ++i) {
                            n += r2 > 0 ? knn_within(tree, fs[i].position, 9, r2, idx, d2)
                                        : tree.knnSearch(fs[i].position, 9, idx, d2);
                          }
                          found += n;
                        });
    });
    *secs = since(t0);
    return found;
  }

  // k-NN (k = 8 + the point itself) and radius (r_I = 2 cm) queries over every sample of
  // frame 0: nanoflann, as the brush and colour balance use it, and NeighbourGrid, as the
  // graph build does.
  Status kdtree() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{1} << 30, &s));
    std::vector<Hypersurfel> fs;
    HV_RETURN_IF_ERROR(
        read_slice_surfels(*s, Hyperslice::time_range(0, 0, s->options().grid.fps), &fs, nullptr));
    const SurfelCloud cloud{fs};
    auto t0 = Clock::now();
    SurfelKdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    report("kdtree", "points", fs.size(), "");
    report("kdtree", "build_M_per_s", fs.size() / since(t0) / 1e6, "M/s");
    const float r2 = static_cast<float>(std::pow(0.02 * s->options().units_per_metre, 2));
    for (int t : threads) {
      double secs = 0;
      knn9_queries(tree, fs, t, 0, &secs);
      report("kdtree", "knn9_M_queries_per_s_t" + std::to_string(t), fs.size() / secs / 1e6, "M/s");
      // The graph cut's query: the same 9 nearest, but only within r_I (knn_within).
      const uint64_t within = knn9_queries(tree, fs, t, r2, &secs);
      report("kdtree", "knn9_within_r_M_queries_per_s_t" + std::to_string(t),
             fs.size() / secs / 1e6, "M/s");
      if (t == threads.front())
        report("kdtree", "knn9_within_r_mean_found", double(within) / fs.size(), "");
      std::atomic<uint64_t> found{0};
      t0 = Clock::now();
      tbb::task_arena(t).execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, fs.size(), 4096),
                          [&](const tbb::blocked_range<size_t>& r) {
                            std::vector<std::pair<uint32_t, float>> hits;
                            nanoflann::SearchParams params;
                            params.sorted = false;
                            uint64_t n = 0;
                            for (size_t i = r.begin(); i != r.end(); ++i)
                              n += tree.radiusSearch(fs[i].position, r2, hits, params);
                            found += n;
                          });
      });
      report("kdtree", "radius2cm_M_queries_per_s_t" + std::to_string(t),
             fs.size() / since(t0) / 1e6, "M/s");
      // The graph cut's query as it runs it now: NeighbourGrid, cells of side r_I, a cell's
      // queries after one another (store/spatial/neighbour_grid.h).
      found = 0;
      t0 = Clock::now();
      const NeighbourGrid grid(fs[0].position, sizeof(Hypersurfel), fs.size(),
                               std::sqrt(r2) * (1 + 1e-4));
      const double grid_secs = since(t0);
      t0 = Clock::now();
      tbb::task_arena(t).execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, grid.cells(), 256),
                          [&](const tbb::blocked_range<size_t>& r) {
                            NeighbourGrid::Candidates cand;
                            uint32_t idx[9];
                            float d2[9];
                            uint64_t n = 0;
                            for (size_t c = r.begin(); c != r.end(); ++c) {
                              grid.gather(grid.cell(c), 1, &cand);
                              for (size_t g = grid.cell_begin(c); g != grid.cell_begin(c + 1);
                                   ++g) {
                                n += cand.knn_within(grid.position(g), 9, r2, idx, d2);
                              }
                            }
                            found += n;
                          });
      });
      const double grid_query_secs = since(t0);
      report("kdtree", "grid_knn9_within_r_M_queries_per_s_t" + std::to_string(t),
             fs.size() / grid_query_secs / 1e6, "M/s");
      report("kdtree", "grid_speedup_over_nanoflann_within_r_t" + std::to_string(t),
             secs / grid_query_secs, "x");
      if (t == threads.front()) {
        report("kdtree", "grid_build_M_per_s", fs.size() / grid_secs / 1e6, "M/s");
        report("kdtree", "grid_knn9_within_r_mean_found", double(found) / fs.size(), "");
      }
    }
    return Status::ok();
  }

#ifdef HV_BENCH_HAVE_PCL
  // PCL's MinCutSegmentation beside hv's cut on the same points and seeds: frame 0 of the
  // 100k case (PCL's segmentation is 3D, one frame). PCL gets z up (its background
  // penalty is a horizontal distance from the seeds' centre) and the figure's radius.
  Status graph_pcl() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{1} << 30, &s));
    CutCase c;
    HV_RETURN_IF_ERROR(make_case(*s, "100k", 1, false, &c));
    std::vector<uint64_t> sel;
    GraphCutStats st;
    HV_RETURN_IF_ERROR(graphcut_select(*s, *c.roi, *c.object, *c.background, c.options, &sel, &st));
    double hv_iou = 0;
    HV_RETURN_IF_ERROR(case_iou(*s, c, sel, &hv_iou));
    std::vector<Hypersurfel> fs;
    HV_RETURN_IF_ERROR(
        read_slice_surfels(*s, Hyperslice::time_range(0, 0, s->options().grid.fps), &fs, nullptr));
    PclCutInput in;
    std::vector<uint64_t> ids;
    for (const Hypersurfel& h : fs) {
      if (!c.roi->contains(h)) continue;
      const int i = static_cast<int>(in.points.size());
      in.points.push_back({h.position[0], -h.position[2], h.position[1]});
      ids.push_back(sample_id(h));
      if (c.object->contains(h))
        in.object.push_back(i);
      else if (c.background->contains(h))
        in.background.push_back(i);
    }
    const double upm = s->options().units_per_metre;
    in.radius = 0.3 * upm;
    in.sigma = 0.02 * upm;  // hv's r_I
    std::vector<int> fg;
    const double pcl_s = pcl_min_cut(in, &fg);
    std::vector<uint64_t> pcl_sel;
    for (int i : fg) pcl_sel.push_back(ids[i]);
    double pcl_iou = 0;
    HV_RETURN_IF_ERROR(case_iou(*s, c, pcl_sel, &pcl_iou));
    report("graph_pcl", "points", in.points.size(), "");
    report("graph_pcl", "object_seeds", in.object.size(), "");
    report("graph_pcl", "background_seeds", in.background.size(), "");
    report("graph_pcl", "hv_seconds", st.build_seconds + st.solve_seconds, "s");
    report("graph_pcl", "hv_iou", hv_iou, "");
    report("graph_pcl", "pcl_seconds", pcl_s, "s");
    report("graph_pcl", "pcl_iou", pcl_iou, "");
    report("graph_pcl", "hv_speedup_over_pcl", pcl_s / (st.build_seconds + st.solve_seconds), "x");
    return Status::ok();
  }
#endif

  // graph_msr: the cut of tests/ops/msr_cut_test.cpp on the MSR Breakdancers sample,
  // frame 0 (its marquee and 12 strokes, tests/ops/data/breakdancers-f000-strokes.toml),
  // and, where PCL is built, PCL's MinCutSegmentation on the same ROI points with the
  // same stroke samples as its foreground and background points. Both are scored on the
  // ROI's samples against the hand-drawn masks' visual hull (the samples inside the mask
  // in both cameras, tests/ops/data/breakdancers-f000-dancer.txt).
#ifdef HV_BENCH_HAVE_OPEN3D
  // Open3D beside hv on the same frames in the same run (bench/open3d_peer.h): the RGB-D
  // chain against hv's ingest, for the synthetic capture and the MSR sample; then Open3D's
  // KDTreeFlann against nanoflann on frame 0's samples.
  Status open3d() {
    Capture synth_cap;
    HV_RETURN_IF_ERROR(ensure_capture(&synth_cap));
    const std::string data =
        std::string(HV_BENCH_SOURCE_DIR) + "/../shared/data/msr_breakdancers_2cam";
    std::vector<std::pair<std::string, Capture>> caps = {{"synthetic", synth_cap}};
    if (std::filesystem::exists(data)) {
      MsrImportOptions mo;
      mo.calib_path = data + "/calibParams-breakdancers-cam0-cam1.txt";
      mo.first_frame = mo.last_frame = 0;
      Capture msr;
      HV_RETURN_IF_ERROR(import_msr(mo, &msr));
      caps.emplace_back("msr", msr);
    }
    for (const auto& [name, cap] : caps) {
      // Open3D's input: the same colour files, depth as 16-bit millimetres (made here, untimed).
      const std::string o3d_dir = dir + "/open3d-" + name;
      std::filesystem::remove_all(o3d_dir);
      std::filesystem::create_directories(o3d_dir);
      std::vector<Open3dFrame> frames;
      uint64_t pixels = 0;
      for (int f = cap.first_frame; f <= cap.last_frame; ++f) {
        for (size_t c = 0; c < cap.cameras.size(); ++c) {
          const CaptureCamera& cc = cap.cameras[c];
          const Camera& cam = cc.camera;
          FrameImages im;
          HV_RETURN_IF_ERROR(load_camera_frame(cap, static_cast<int>(c), f, &im));
          std::vector<uint16_t> mm(im.depth.size(), 0);
          const Eigen::Matrix3d c_inv = cam.R.transpose() * cam.K.inverse();
          for (int row = 0; row < cam.height; ++row) {
            for (int u = 0; u < cam.width; ++u) {
              const size_t i = static_cast<size_t>(row) * cam.width + u;
              double z = im.depth[i];
              if (cc.encoding.world_z &&
                  z > 0) {  // camera z of a world-z depth (ingest/src/backproject.cpp)
                const Eigen::Vector3d r = c_inv * Eigen::Vector3d(u, cam.v_of_row(row), 1.0);
                z = std::abs(r.z()) > 1e-12 ? (z - cam.centre().z()) / r.z() : 0;
              }
              const double metres = z / cap.units_per_metre;
              mm[cam.bottom_left_origin ? (cam.height - 1 - row) * cam.width + u : i] =
                  static_cast<uint16_t>(std::clamp(std::lround(metres * 1000), 0L, 65535L));
            }
          }
          Open3dFrame of;
          of.colour = cap.resolve(cc.colour, f);
          of.depth = o3d_dir + "/depth-" + std::to_string(f) + "-" + std::to_string(c) + ".png";
          ImageWriteSpec spec;
          spec.width = cam.width;
          spec.height = cam.height;
          spec.channels = 1;
          spec.type = PixelType::kUInt16;
          HV_RETURN_IF_ERROR(write_image_file(of.depth, spec, mm.data()));
          of.width = cam.width;
          of.height = cam.height;
          Eigen::Matrix3d K = cam.K;
          if (cam.bottom_left_origin)
            K(1, 1) = -K(1, 1), K(1, 2) = cam.height - 1 - K(1, 2);  // rows from the top
          for (int r = 0; r < 3; ++r) {
            for (int k = 0; k < 3; ++k) of.K[r * 3 + k] = K(r, k);
          }
          of.world_to_camera.fill(0);
          for (int r = 0; r < 3; ++r) {
            for (int k = 0; k < 3; ++k) of.world_to_camera[r * 4 + k] = cam.R(r, k);
            of.world_to_camera[r * 4 + 3] = cam.t(r) / cap.units_per_metre;
          }
          of.world_to_camera[15] = 1;
          frames.push_back(of);
          pixels += static_cast<uint64_t>(cam.width) * cam.height;
        }
      }
      const Open3dChain o3d = open3d_rgbd_chain(frames, 1000.0, 1000.0, o3d_dir);
      // hv's ingest of the same frames, 2 threads (PLY export is a job step; ingest writes the
      // store).
      const std::string store_dir = dir + "/open3d-hv-" + name;
      std::filesystem::remove_all(store_dir);
      std::unique_ptr<Store> store;
      HV_RETURN_IF_ERROR(
          Store::create(Env::posix(), store_dir, store_options_for(cap), 1 << 20, &store));
      IngestOptions opt;
      opt.threads = 2;
      IngestReport r;
      HV_RETURN_IF_ERROR(ingest_capture(cap, store.get(), opt, &r));
      const std::string w = "open3d/" + name;
      report(w, "pixels", pixels, "");
      report(w, "open3d_chain_seconds", o3d.seconds, "s");
      report(w, "open3d_points", o3d.points, "");
      report(w, "open3d_Mpx_per_s", pixels / o3d.seconds / 1e6, "Mpx/s");
      report(w, "hv_ingest_seconds_t2", r.seconds, "s");
      report(w, "hv_hypersurfels", r.surfels_written, "");
      report(w, "hv_Mpx_per_s_t2", pixels / r.seconds / 1e6, "Mpx/s");
      report(w, "hv_speedup_over_open3d", o3d.seconds / r.seconds, "x");
    }
    // kd-trees: k = 9 over frame 0's samples of the bench store.
    if (!Store::exists(Env::posix(), store_path())) HV_RETURN_IF_ERROR(ingest());
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(size_t{1} << 30, &s));
    std::vector<Hypersurfel> fs;
    HV_RETURN_IF_ERROR(
        read_slice_surfels(*s, Hyperslice::time_range(0, 0, s->options().grid.fps), &fs, nullptr));
    std::vector<std::array<float, 3>> pts;
    for (const Hypersurfel& h : fs) pts.push_back({h.position[0], h.position[1], h.position[2]});
    const SurfelCloud cloud{fs};
    SurfelKdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    tree.buildIndex();
    for (int t : threads) {
      double hv_s = 0;
      knn9_queries(tree, fs, t, 0, &hv_s);
      const double o3d_s = open3d_knn_seconds(pts, 9, t);
      const std::string tt = "_t" + std::to_string(t);
      report("open3d/kdtree", "nanoflann_knn9_M_per_s" + tt, fs.size() / hv_s / 1e6, "M/s");
      report("open3d/kdtree", "open3d_knn9_M_per_s" + tt, fs.size() / o3d_s / 1e6, "M/s");
      report("open3d/kdtree", "nanoflann_over_open3d" + tt, o3d_s / hv_s, "x");
    }
    return Status::ok();
  }
#endif

  std::string msr_store_dir() const { return dir + "/msr-store"; }

  // Frame 0 of the MSR Breakdancers sample (shared/data), both cameras, ingested into
  // msr_store_dir() and opened. Made anew each run, so it is ingested with this build's
  // defaults and format (a kept one would be scored as the hv that wrote it ingested it).
  // `depth_error`, if given, gets the capture's by camera.
  Status msr_store(std::unique_ptr<Store>* s, std::vector<double>* depth_error = nullptr) {
    const std::string data =
        std::string(HV_BENCH_SOURCE_DIR) + "/../shared/data/msr_breakdancers_2cam";
    const std::string store_dir = msr_store_dir();
    std::filesystem::remove_all(store_dir);
    {
      MsrImportOptions mo;
      mo.calib_path = data + "/calibParams-breakdancers-cam0-cam1.txt";
      mo.first_frame = mo.last_frame = 0;
      Capture cap;
      HV_RETURN_IF_ERROR(import_msr(mo, &cap));
      for (const CaptureCamera& cc : cap.cameras) {
        if (depth_error) depth_error->push_back(cc.camera.depth_error);
      }
      std::unique_ptr<Store> w;
      HV_RETURN_IF_ERROR(
          Store::create(Env::posix(), store_dir, store_options_for(cap), 1 << 20, &w));
      IngestReport r;
      HV_RETURN_IF_ERROR(ingest_capture(cap, w.get(), IngestOptions{}, &r));
    }
    return Store::open(Env::posix(), store_dir, OpenMode::kReadOnly, size_t{1} << 30, s);
  }

  // EWA splatting of real footage at its own resolution: the MSR sample's frame 0 (both
  // cameras) rendered at each camera's view, 1024x768, plain and view-weighted, at each
  // of --threads; beside it the nearest-point forward warp of the same samples. A splat
  // covers about 4.6 pixels here, against 22.7 in `splat`'s magnified synthetic view, so
  // this measures what a splat costs besides its fragments.
  Status splat_msr() {
    std::unique_ptr<Store> s;
    std::vector<double> depth_error;
    HV_RETURN_IF_ERROR(msr_store(&s, &depth_error));
    std::vector<SliceSample> in;
    HV_RETURN_IF_ERROR(
        read_slice(*s, Hyperslice::time_range(0, 0, s->options().grid.fps), 0, &in, nullptr));
    report("splat_msr", "samples", in.size(), "");
    SplatScratch scratch;
    for (const Camera& cam : s->rig()) {
      splat_rows("splat_msr/" + cam.name, in, cam, s->rig(), 3, 3, &scratch, depth_error);
    }
    return Status::ok();
  }

  Status graph_msr() {
    const std::string store_dir = msr_store_dir();
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(msr_store(&s));
    // The strokes, as a job step.
    const std::string job_path = dir + "/msr-cut.toml";
    {
      std::ifstream in(std::string(HV_BENCH_SOURCE_DIR) +
                       "/tests/ops/data/breakdancers-f000-strokes.toml");
      std::stringstream frag;
      frag << in.rdbuf();
      std::ofstream out(job_path);
      out << "[job]\nstore = \"" << store_dir
          << "\"\n\n[[step]]\nop = \"ops.select.graphcut\"\nname = \"dancer\"\n"
          << frag.str();
    }
    Job job;
    HV_RETURN_IF_ERROR(parse_job(job_path, {}, &job));
    const JobStep& step = job.steps.at(0);
    const double fps = s->options().grid.fps, upm = s->options().units_per_metre;
    const Camera& cam0 = s->rig().at(0);
    const auto& m = step.at("roi_marquees").strokes.at(0).points;
    const ScreenRegion roi = ScreenRegion::marquee(cam0, m[0], m[1], m[2], m[3], 0, 0, fps);
    std::unique_ptr<SphereRegion> side[2];
    const char* options[2] = {"object_strokes", "background_strokes"};
    for (int k = 0; k < 2; ++k) {
      std::vector<BrushDab> dabs;
      StrokeZBuffer zb;
      for (size_t i = 0; i < step.at(options[k]).strokes.size(); ++i) {
        HV_RETURN_IF_ERROR(
            stroke_dabs(*s, step, options[k], i, cam0, static_cast<int>(i), &zb, &dabs));
      }
      side[k] = std::make_unique<SphereRegion>(dabs, step.number("radius") * upm, fps);
    }
    GraphCutOptions o;
    o.grid_arcs = step.flag("grid_arcs");
    std::vector<uint64_t> hv_sel;
    GraphCutStats st;
    HV_RETURN_IF_ERROR(graphcut_select(*s, roi, *side[0], *side[1], o, &hv_sel, &st));
    // Ground truth: the ROI's samples inside the dancer's mask in both cameras.
    std::vector<std::unique_ptr<Region>> masks;
    std::ifstream mf(std::string(HV_BENCH_SOURCE_DIR) +
                     "/tests/ops/data/breakdancers-f000-dancer.txt");
    for (std::string line; std::getline(mf, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream in(line);
      std::string name, xy;
      in >> name;
      std::vector<Eigen::Vector2d> poly;
      while (in >> xy) {
        double x = 0, y = 0;
        if (std::sscanf(xy.c_str(), "%lf,%lf", &x, &y) == 2) poly.emplace_back(x, y);
      }
      for (const Camera& c : s->rig()) {
        if (c.name == name) masks.push_back(std::make_unique<ScreenRegion>(c, poly, 0, 0, fps));
      }
    }
    if (masks.size() != 2)
      return Status::invalid_argument("graph_msr: the masks file needs cam0 and cam1");
    const AllOfRegion truth(std::move(masks));
    std::vector<Hypersurfel> fs;
    HV_RETURN_IF_ERROR(read_slice_surfels(*s, Hyperslice::time_range(0, 0, fps), &fs, nullptr));
    std::vector<uint64_t> truth_ids;
    for (const Hypersurfel& h : fs) {
      if (roi.contains(h) && truth.contains(h)) truth_ids.push_back(sample_id(h));
    }
    auto iou = [&](std::vector<uint64_t> ids) {
      std::sort(ids.begin(), ids.end());
      std::vector<uint64_t> both;
      std::set_intersection(ids.begin(), ids.end(), truth_ids.begin(), truth_ids.end(),
                            std::back_inserter(both));
      return static_cast<double>(both.size()) / (ids.size() + truth_ids.size() - both.size());
    };
    std::sort(truth_ids.begin(), truth_ids.end());
    report("graph_msr", "roi_nodes", st.nodes, "");
    report("graph_msr", "hv_build_seconds", st.build_seconds, "s");
    report("graph_msr", "hv_solve_seconds", st.solve_seconds, "s");
    report("graph_msr", "hv_sample_iou", iou(hv_sel), "");
#ifdef HV_BENCH_HAVE_PCL
    PclCutInput in;
    std::vector<uint64_t> ids;
    for (const Hypersurfel& h : fs) {
      if (!roi.contains(h)) continue;
      const int i = static_cast<int>(in.points.size());
      in.points.push_back({h.position[0], -h.position[2], h.position[1]});
      ids.push_back(sample_id(h));
      if (side[0]->contains(h))
        in.object.push_back(i);
      else if (side[1]->contains(h))
        in.background.push_back(i);
    }
    in.radius = 1.0 * upm;  // the dancer is about 2 m across
    in.sigma = 0.02 * upm;  // hv's r_I
    std::vector<int> fg;
    const double pcl_s = pcl_min_cut(in, &fg);
    std::vector<uint64_t> pcl_sel;
    for (int i : fg) pcl_sel.push_back(ids[i]);
    report("graph_msr", "pcl_seconds", pcl_s, "s");
    report("graph_msr", "pcl_sample_iou", iou(pcl_sel), "");
#endif
    return Status::ok();
  }

  Status codec() {
    std::unique_ptr<Store> s;
    HV_RETURN_IF_ERROR(open_store(16 << 20, &s));
    const Grid& g = s->options().grid;
    struct Acc {
      double bytes = 0, err = 0, enc = 0, dec = 0;
    };
    std::map<std::string, Acc> acc;
    uint64_t n = 0;
    int tiles = 0;
    for (const TileKey& k : s->tile_keys()) {
      if (tiles++ % 4) continue;  // a quarter of the tiles is plenty
      TileCache::Handle h;
      HV_RETURN_IF_ERROR(s->read_tile(k, &h));
      const auto& all = h.tile().surfels;
      n += all.size();
      // Same attribute set for every codec: position and colour (others zeroed; the
      // normal, derived from the zero tangents, is zero too).
      std::vector<Hypersurfel> pc(all.size());
      for (size_t i = 0; i < all.size(); ++i) {
        pc[i] = Hypersurfel{};
        std::copy(all[i].position, all[i].position + 3, pc[i].position);
        std::copy(all[i].colour, all[i].colour + 3, pc[i].colour);
      }
      const std::vector<Camera> no_rig;
      for (TileCodec c : {TileCodec::kZstd, TileCodec::kZstdQ16, TileCodec::kZstdLossy}) {
        for (int subset = 0; subset < 3; ++subset) {  // all; all without the rig; pos+colour
          const auto& in = subset == 2 ? pc : all;  // pos+colour: zero tangents, nothing to predict
          const std::string name = std::string(codec_name(c)) + (subset == 2   ? "/pos+colour"
                                                                 : subset == 1 ? "/all_no_rig"
                                                                               : "/all");
          auto t0 = Clock::now();
          const EncodedBlock b =
              encode_tile_block(g, c, 3, k, in.data(), in.size(), subset == 0 ? s->rig() : no_rig);
          acc[name].enc += since(t0);
          std::vector<Hypersurfel> out;
          t0 = Clock::now();
          HV_RETURN_IF_ERROR(decode_tile_block(b.bytes, g, k, "bench", &out));
          acc[name].dec += since(t0);
          acc[name].bytes += b.bytes.size();
          if (c == TileCodec::kZstd &&
              std::memcmp(out.data(), in.data(), in.size() * sizeof(Hypersurfel)) != 0) {
            return Status::corruption("codec: " + name + " did not decode to its input");
          }
          for (size_t i = 0; i < in.size(); ++i) {
            for (int a = 0; a < 3; ++a)
              acc[name].err =
                  std::max(acc[name].err, std::abs(double(out[i].position[a]) - in[i].position[a]));
          }
        }
      }
      for (int bits : {14, 16}) {
        for (int with_normals = 0; with_normals < 2; ++with_normals) {
          const DracoResult r = draco_encode(with_normals ? all : pc, bits, with_normals ? 10 : 0);
          Acc& a = acc["draco-q" + std::to_string(bits) +
                       (with_normals ? "/pos+normal(q10)+colour" : "/pos+colour")];
          a.bytes += r.bytes;
          a.err = std::max(a.err, r.max_pos_error);
          a.enc += r.encode_seconds;
          a.dec += r.decode_seconds;
        }
      }
    }
    for (const auto& [name, a] : acc) {
      report("codec/" + name, "bytes_per_hypersurfel", a.bytes / n, "B");
      report("codec/" + name, "max_position_error_mm", a.err / s->options().units_per_metre * 1e3,
             "mm");
      report("codec/" + name, "encode_M_per_s", n / a.enc / 1e6, "M/s");
      report("codec/" + name, "decode_M_per_s", n / a.dec / 1e6, "M/s");
    }
    return Status::ok();
  }
};

}  // namespace
}  // namespace hv::bench

int main(int argc, char** argv) {
  // Large allocations on transparent huge pages, as hv's frame commands run
  // (jobs/system/huge_pages.h); HV_HUGE_PAGES=0 measures without.
  hv::reexec_with_huge_pages(argv);
  hv::bench::Bench b;
  std::string workloads =
      "ingest,seq_write,tile_read_cold,tile_read_hot,codec,slice_cold,slice_warm,splat";
  std::string json;
  CLI::App app{"hv_bench: named workloads over hv's stages (docs/PERFORMANCE.md)"};
  app.add_option("--workloads", workloads,
                 "Comma list: ingest, seq_write, tile_read_cold, tile_read_hot, codec, slice_cold, "
                 "slice_warm, splat, graph, graph_windowed, kdtree, graph_pcl (with PCL), open3d "
                 "(with Open3D), splat_msr, graph_msr, render_sequence, growth, store_open, edit, "
                 "composite, startup, quality")
      ->capture_default_str();
  app.add_option("--dir", b.dir, "Scratch folder (the capture is kept and reused)")
      ->capture_default_str();
  app.add_option("--cameras", b.synth.cameras, "Synthetic capture: cameras")->capture_default_str();
  app.add_option("--width", b.synth.width, "Synthetic capture: width")->capture_default_str();
  app.add_option("--height", b.synth.height, "Synthetic capture: height")->capture_default_str();
  app.add_option("--frames", b.synth.frames, "Synthetic capture: frames")->capture_default_str();
  app.add_option("--threads", b.threads,
                 "Thread counts for ingest, splat, splat_msr, graph and kdtree")
      ->delimiter(',');
  app.add_option("--slice-passes", b.slice_passes,
                 "slice_warm: timed passes over every frame (one is about 0.2 s; more steady the "
                 "figure on a noisy machine)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--graph-cases", b.graph_cases, "graph: the cases to run (100k, 1M, 5M)")
      ->delimiter(',')
      ->check(CLI::IsMember({"100k", "1M", "5M"}))
      ->capture_default_str();
  app.add_option("--store", b.measured_store,
                 "store_open: measure the open of this store (yours) instead of making its own");
  app.add_option("--capture", b.quality_capture,
                 "quality: the capture manifest to score (default: the synthetic capture)");
  app.add_option("--truth", b.quality_truth,
                 "quality: a manifest of ground-truth views to score too, each rendered from "
                 "every camera (default: truth/views.toml beside the capture, if there)");
  app.add_option("--supersample", b.synth.supersample,
                 "Synthetic capture: colour integrated over an N x N grid of rays a pixel "
                 "(hv synth --supersample)")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  app.add_option("--dump", b.quality_dump,
                 "quality: write each scored view's render, truth and forward warp as PNGs here");
  app.add_option("--grazing", b.quality_grazing,
                 "quality: steep surfaces at ingest, clamp (the default, as hv ingest) or drop")
      ->check(CLI::IsMember({"clamp", "drop"}));
  app.add_option("--codec", b.quality_codec,
                 "quality: the tile codec of its stores (zstd, zstd-q16, lossy)");
  app.add_option("--frame", b.quality_frame,
                 "quality: the frame to score (default: the capture's first)");
  app.add_option("--splat-scale", b.quality_splat.splat_scale, "quality: splat_scale")
      ->capture_default_str();
  app.add_option("--lowpass", b.quality_splat.lowpass, "quality: lowpass, px^2")
      ->capture_default_str();
  app.add_option("--cutoff", b.quality_splat.cutoff, "quality: cutoff, standard deviations")
      ->capture_default_str();
  app.add_option("--colour-power", b.quality_splat.colour_power, "quality: colour_power")
      ->capture_default_str();
  app.add_option("--view-power", b.quality_splat.view_power, "quality: view_power")
      ->capture_default_str();
  app.add_option("--boundary-alpha", b.quality_splat.boundary_alpha, "quality: boundary_alpha")
      ->capture_default_str();
  app.add_option("--depth-tolerance", b.quality_splat.depth_tolerance, "quality: depth_tolerance")
      ->capture_default_str();
  app.add_option("--surface-radius", b.quality_splat.surface_radius,
                 "quality, splat, splat_msr: surface_radius, standard deviations")
      ->capture_default_str();
  app.add_option("--depth-error", b.quality_depth_error,
                 "quality: every camera's depth_error (the depth's std-dev a unit of distance; "
                 "default: the capture's)")
      ->check(CLI::Range(0.0, 0.5));
  bool compare = false;
  app.add_flag("--compare", compare,
               "Run the side-by-side workloads on the same frames (ingest and a plain sequential "
               "write; cold slices "
               "and a plain read of their bytes; warm slices and a memcpy of the decoded bytes; "
               "splatting and the "
               "nearest-point forward warp; the graph cut's neighbour grid and nanoflann; PCL and "
               "Open3D where built) "
               "and end with their ratios; --workloads, if given too, replaces the list");
  app.add_option("--json", json, "Also write every figure to this JSON file");
  CLI11_PARSE(app, argc, argv);
  if (compare && app.count("--workloads") == 0) {
    workloads = "ingest,seq_write,slice_cold,slice_warm,splat,kdtree";
#ifdef HV_BENCH_HAVE_PCL
    workloads += ",graph_pcl";
#endif
#ifdef HV_BENCH_HAVE_OPEN3D
    workloads += ",open3d";
#endif
  }
  std::filesystem::create_directories(b.dir);
  std::stringstream ss(workloads);
  std::string w;
  while (std::getline(ss, w, ',')) {
    hv::Status s;
    if (w == "ingest")
      s = b.ingest();
    else if (w == "seq_write")
      s = b.seq_write();
    else if (w == "tile_read_cold")
      s = b.tile_read_cold();
    else if (w == "tile_read_hot")
      s = b.tile_read_hot();
    else if (w == "codec")
      s = b.codec();
    else if (w == "slice_cold")
      s = b.slices(false);
    else if (w == "slice_warm")
      s = b.slices(true);
    else if (w == "splat")
      s = b.splat();
    else if (w == "render_sequence")
      s = b.render_sequence();
    else if (w == "edit")
      s = b.edit();
    else if (w == "composite")
      s = b.composite();
    else if (w == "graph")
      s = b.graph();
    else if (w == "graph_windowed")
      s = b.graph_windowed();
    else if (w == "kdtree")
      s = b.kdtree();
    else if (w == "splat_msr")
      s = b.splat_msr();
    else if (w == "growth")
      s = b.growth();
    else if (w == "store_open")
      s = b.store_open();
    else if (w == "graph_msr")
      s = b.graph_msr();
    else if (w == "startup")
      s = b.startup();
    else if (w == "quality")
      s = b.quality();
#ifdef HV_BENCH_HAVE_PCL
    else if (w == "graph_pcl")
      s = b.graph_pcl();
#endif
#ifdef HV_BENCH_HAVE_OPEN3D
    else if (w == "open3d")
      s = b.open3d();
#endif
    else
      s = hv::Status::invalid_argument("unknown workload '" + w + "'");
    if (!s.is_ok()) {
      std::fprintf(stderr, "hv_bench %s: %s\n", w.c_str(), s.to_string().c_str());
      return 1;
    }
  }
  std::printf("%-16s %-34s %14.1f %s\n", "process", "peak_rss", hv::peak_rss_bytes() / 1048576.0,
              "MiB");
  if (compare) {
    // The ratios again, together: each is hv's figure beside its peer's in this run (the
    // metric's name says which over which), so machines and days compare by ratio.
    std::printf("\nside by side, this run, this machine:\n");
    for (const auto& r : b.ratios)
      std::printf("  %-28s %-44s %10.3f x\n", r.workload.c_str(), r.metric.c_str(), r.value);
  }
  if (!json.empty()) {
    std::ofstream f(json);
    f << b.results.dump(2) << "\n";
  }
  return 0;
}
