// The ingest pipeline end to end on synthetic footage, through the library.
#include "ingest/ingest.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "ingest/synth/synth.h"
#include "tests/support/test_support.h"

namespace hv {
namespace {

struct Fixture {
  test::ScratchDir dir{"ingest"};
  Capture capture;
  Fixture() {
    SynthOptions o;
    o.cameras = 2;
    o.width = 96;
    o.height = 72;
    o.frames = 10;
    EXPECT_TRUE(synthesise(o, dir / "cap", &capture).is_ok());
  }
};

Fixture& fixture() {
  static Fixture* f = new Fixture;
  return *f;
}

Status ingest_into(const std::string& path, const IngestOptions& opt, IngestReport* report,
                   const Capture* cap = nullptr) {
  const Capture& c = cap ? *cap : fixture().capture;
  std::unique_ptr<Store> store;
  if (Store::exists(Env::posix(), path)) {
    HV_RETURN_IF_ERROR(Store::open(Env::posix(), path, OpenMode::kWriter, 1 << 20, &store));
  } else {
    StoreOptions so;
    so.grid.fps = c.fps;
    so.grid.cell_size = 0.5;
    so.grid.cell_frames = 4;
    HV_RETURN_IF_ERROR(Store::create(Env::posix(), path, so, 1 << 20, &store));
  }
  return ingest_capture(c, store.get(), opt, report);
}

TEST(Ingest, EverySampleLandsInItsTileWithItsLabel) {
  test::ScratchDir d("ingest-tiles");
  IngestReport r;
  ASSERT_TRUE(ingest_into(d / "s", IngestOptions{}, &r).is_ok());
  EXPECT_EQ(r.frames_ingested, 10);
  EXPECT_EQ(r.backproject.pixels, 10u * 2 * 96 * 72);
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), d / "s", OpenMode::kReadOnly, 64 << 20, &s).is_ok());
  const StoreSummary sum = s->summary();
  EXPECT_EQ(sum.hypersurfels, r.surfels_written);
  EXPECT_EQ(sum.frames.size(), 10u);
  std::set<uint32_t> labels;
  uint64_t n = 0;
  for (const TileKey& k : s->tile_keys()) {
    TileCache::Handle h;
    ASSERT_TRUE(s->read_tile(k, &h).is_ok());
    for (const Hypersurfel& x : h.tile().surfels) {
      ASSERT_EQ(s->options().grid.key_of(x.position, x.t), k) << x.to_string();
      labels.insert(x.label);
      const float len = std::sqrt(x.normal[0] * x.normal[0] + x.normal[1] * x.normal[1] +
                                  x.normal[2] * x.normal[2]);
      ASSERT_NEAR(len, 1.0f, 1e-4f);
      ++n;
    }
  }
  EXPECT_EQ(n, sum.hypersurfels);
  EXPECT_TRUE(labels.count(kSynthFigure) && labels.count(kSynthFloor) && labels.count(kSynthWalls));
}

TEST(Ingest, OneAndTwoThreadsGiveBitIdenticalStores) {
  test::ScratchDir d("ingest-threads");
  IngestOptions one, two;
  one.threads = 1;
  two.threads = 2;
  two.merge_voxel_m = one.merge_voxel_m = 0.01;
  IngestReport r;
  ASSERT_TRUE(ingest_into(d / "one", one, &r).is_ok());
  ASSERT_TRUE(ingest_into(d / "two", two, &r).is_ok());
  EXPECT_GT(r.frames_in_flight, 1);
  EXPECT_EQ(test::store_digest(d / "one"), test::store_digest(d / "two"));
}

TEST(Ingest, RedundancyReductionAndOutlierRemovalAreMeasured) {
  test::ScratchDir d("ingest-clean");
  IngestOptions plain, clean;
  // At 96x72 a pixel covers about 5 cm at 4 m: voxel and radius sized to that sampling.
  clean.merge_voxel_m = 0.1;
  clean.outlier_radius_m = 0.2;
  clean.outlier_min_neighbours = 3;
  IngestReport a, b;
  ASSERT_TRUE(ingest_into(d / "plain", plain, &a).is_ok());
  ASSERT_TRUE(ingest_into(d / "clean", clean, &b).is_ok());
  EXPECT_EQ(a.cleanup.merged_away + a.cleanup.outliers_removed, 0u);
  EXPECT_GT(b.cleanup.merged_away, a.surfels_written / 20)
      << "two overlapping cameras share surfaces";
  EXPECT_EQ(b.surfels_written + b.cleanup.merged_away + b.cleanup.outliers_removed,
            a.surfels_written);
  std::printf("[ figures  ] merge 10 cm: %llu of %llu samples dropped; outliers: %llu\n",
              static_cast<unsigned long long>(b.cleanup.merged_away),
              static_cast<unsigned long long>(a.surfels_written),
              static_cast<unsigned long long>(b.cleanup.outliers_removed));
}

TEST(Ingest, NaNDepthMidSequenceLeavesStoreAsItWasAndResumeFinishesIt) {
  test::ScratchDir d("ingest-nan");
  const std::string cap_dir = d / "cap";
  std::filesystem::copy(fixture().dir / "cap", cap_dir, std::filesystem::copy_options::recursive);
  Capture cap;
  ASSERT_TRUE(load_capture(cap_dir + "/capture.toml", &cap).is_ok());
  // Poison frame 7 of cam1 with a NaN (the header check cannot see it).
  const std::string victim = cap_dir + "/cam1/depth-0007.exr";
  const std::string good = test::read_text(victim);
  {
    FrameImages img;
    ASSERT_TRUE(load_camera_frame(cap, 1, 7, &img).is_ok());
    img.depth[100] = NAN;
    auto out = OIIO::ImageOutput::create(victim);
    OIIO::ImageSpec spec(img.width, img.height, 1, OIIO::TypeDesc::FLOAT);
    ASSERT_TRUE(out->open(victim, spec) &&
                out->write_image(OIIO::TypeDesc::FLOAT, img.depth.data()) && out->close());
  }
  IngestOptions opt;
  opt.checkpoint_frames = 2;
  opt.threads = 1;
  IngestReport r;
  Status s = ingest_into(d / "s", opt, &r, &cap);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("cam1/depth-0007.exr"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("(4, 1)"), std::string::npos) << s.message();
  EXPECT_EQ(test::store_hypersurfels(d / "s"), 0u) << "nothing visible after a failed ingest";
  {
    std::unique_ptr<Store> st;
    ASSERT_TRUE(Store::open(Env::posix(), d / "s", OpenMode::kReadOnly, 1 << 20, &st).is_ok());
    ASSERT_TRUE(st->summary().has_pending);
    EXPECT_EQ(st->summary().pending.frames_done.size(), 6u) << "frames 0-5 were checkpointed";
  }
  test::write_text(victim, good);  // the user fixes the frame
  opt.resume = true;
  ASSERT_TRUE(ingest_into(d / "s", opt, &r, &cap).is_ok());
  EXPECT_EQ(r.frames_resumed, 6);
  EXPECT_EQ(r.frames_ingested, 4);
  opt.resume = false;
  ASSERT_TRUE(ingest_into(d / "clean", opt, &r, &cap).is_ok());
  EXPECT_EQ(test::store_digest(d / "s"), test::store_digest(d / "clean"));
}

TEST(Ingest, ResumeRefusesAnotherCaptureAndDuplicateFrames) {
  test::ScratchDir d("ingest-refuse");
  IngestReport r;
  ASSERT_TRUE(ingest_into(d / "s", IngestOptions{}, &r).is_ok());
  Status s = ingest_into(d / "s", IngestOptions{}, &r);
  EXPECT_TRUE(s.is_invalid_argument());
  EXPECT_NE(s.message().find("already holds frame 0"), std::string::npos) << s.message();
  // --resume of the very ingest that committed: nothing to do, nothing written.
  const std::string before = test::store_digest(d / "s");
  IngestOptions resume;
  resume.resume = true;
  ASSERT_TRUE(ingest_into(d / "s", resume, &r).is_ok());
  EXPECT_TRUE(r.already_complete);
  EXPECT_EQ(r.frames_ingested, 0);
  EXPECT_EQ(test::store_digest(d / "s"), before);
  // --resume with other options is another ingest: refused as without --resume.
  resume.merge_voxel_m = 0.01;
  s = ingest_into(d / "s", resume, &r);
  EXPECT_TRUE(s.is_invalid_argument());
  EXPECT_NE(s.message().find("already holds frame 0"), std::string::npos) << s.message();
}

TEST(Ingest, BudgetBelowOneFrameIsRefused) {
  test::ScratchDir d("ingest-mem");
  IngestOptions opt;
  opt.mem_bytes = 1000;
  IngestReport r;
  Status s = ingest_into(d / "s", opt, &r);
  EXPECT_TRUE(s.is_invalid_argument());
  EXPECT_NE(s.message().find("--mem"), std::string::npos) << s.message();
  EXPECT_EQ(test::store_hypersurfels(d / "s"), 0u);
}

}  // namespace
}  // namespace hv
