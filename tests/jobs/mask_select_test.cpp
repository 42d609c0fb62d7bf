// Masks in (issue 42): ops.select tool = "mask" takes a matte painted in a capture camera,
// one image per frame (here the synthetic capture's ground-truth figure ids, as a roto
// artist would paint it), and selects the samples whose pixel in that camera is inside it
// at their frame. Checked against the ground truth: the camera's own samples of the
// figure are the selection's in its view, pixel for pixel; the cutout renders the matte;
// a missing frame or a matte of another size is one clear error and nothing is written.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "ingest/frame_images.h"
#include "ingest/synth/synth.h"
#include "ops/select.h"
#include "tests/support/store_builder.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

void write_grey_png(const std::string& path, int w, int h, const std::vector<uint8_t>& px) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, 1, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
  out->close();
}

TEST(MaskSelect, ARotoMatteInACaptureCameraSelectsWhatItCovers) {
  static test::SynthStore* scene = new test::SynthStore(test::small_synth(4));
  test::ScratchDir d("maskselect");
  fs::copy(scene->store, d / "store", fs::copy_options::recursive);
  const Capture& cap = scene->capture;
  const int cam = 1;
  fs::create_directories(d / "roto");
  std::vector<std::vector<uint8_t>> mattes;
  int w = 0, h = 0;
  for (int f = 0; f < 4; ++f) {
    FrameImages img;
    ASSERT_TRUE(load_camera_frame(cap, cam, f, &img).is_ok());
    w = img.width, h = img.height;
    std::vector<uint8_t> m(img.ids.size());
    for (size_t i = 0; i < m.size(); ++i) m[i] = img.ids[i] == kSynthFigure ? 255 : 0;
    char name[64];
    std::snprintf(name, sizeof(name), "roto/cam1-%04d.png", f);
    write_grey_png(d / name, w, h, m);
    mattes.push_back(m);
  }
  const std::string head = "[job]\nstore = \"" + d / "store" +
                           "\"\n\n[[step]]\nop = \"ops.select\"\nname = \"fig\"\n"
                           "tool = \"mask\"\ncamera = \"cam1\"\n";
  test::write_text(
      d / "j.toml",
      head + "mask = \"" + d / "roto/cam1-{frame:04}.png" +
          "\"\n\n"
          "[[step]]\nop = \"ops.slice\"\n\n[[step]]\nop = \"render.splat\"\ncamera = \"cam1\"\n"
          "selection = \"fig\"\nexr = false\noutput = \"" +
          d / "cut/f-{frame}" + "\"\n");
  test::RunResult r = test::run_hv("run -q " + d / "j.toml");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // The camera's own samples: a sample's id names its pixel (provenance_id).
  std::unique_ptr<Store> s;
  ASSERT_TRUE(Store::open(Env::posix(), d / "store", OpenMode::kReadOnly, 64 << 20, &s).is_ok());
  uint32_t mask = 0;
  ASSERT_TRUE(selection_mask(*s, "fig", &mask).is_ok());
  size_t inter = 0, uni = 0, selected = 0, outside = 0;
  const Camera& c1 = cap.cameras[cam].camera;
  for (const Hypersurfel& x : test::all_surfels(*s)) {
    const bool sel = (x.selection & mask) != 0;
    selected += sel;
    const long f = std::lround(x.t * cap.fps);
    double u, v, z;
    if (sel &&
        (!c1.project(Eigen::Vector3d(x.position[0], x.position[1], x.position[2]), &u, &v, &z) ||
         mattes[f][std::lround(c1.row_of_v(v)) * w + std::lround(u)] == 0)) {
      ++outside;  // every selected sample lies inside the matte in the camera's view
    }
    if (x.camera != cam || (x.id & kIdMadeByEdit)) continue;
    const size_t pixel = x.id & (kIdMaxPixels - 1);
    const bool in = mattes[f][pixel] != 0;
    inter += in && sel;
    uni += in || sel;
  }
  const double iou = uni ? static_cast<double>(inter) / uni : 0;
  std::printf(
      "[ figures  ] mask selection: %zu samples; cam1's own samples against the matte IoU %.4f; "
      "%zu outside it\n",
      selected, iou, outside);
  EXPECT_GE(iou, 0.99);
  EXPECT_EQ(outside, 0u);
  // The cutout seen from the camera is the matte.
  for (int f = 0; f < 4; ++f) {
    auto in = OIIO::ImageInput::open(d / ("cut/f-" + std::to_string(f) + ".png"));
    ASSERT_TRUE(in);
    std::vector<uint8_t> px(static_cast<size_t>(w) * h * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data()));
    size_t i2 = 0, u2 = 0;
    for (size_t i = 0; i < mattes[f].size(); ++i) {
      const bool a = px[4 * i + 3] >= 128, m = mattes[f][i] != 0;
      i2 += a && m;
      u2 += a || m;
    }
    const double cut_iou = u2 ? static_cast<double>(i2) / u2 : 0;
    std::printf("[ figures  ] frame %d: the cutout's alpha against the matte IoU %.4f\n", f,
                cut_iou);
    EXPECT_GE(cut_iou, 0.95)
        << f;  // its silhouette is matted: 0.969 to 0.991 measured at 160 x 120
  }

  // Bad mattes: refused before anything is written.
  const std::string digest = test::store_digest(d / "store");
  fs::remove(d / "roto/cam1-0002.png");
  test::write_text(d / "bad.toml", head + "mask = \"" + d / "roto/cam1-{frame:04}.png" + "\"\n");
  r = test::run_hv("run -q " + d / "bad.toml");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("option 'mask': " + d / "roto/cam1-0002.png: no such mask image"),
            std::string::npos)
      << r.output;
  write_grey_png(d / "roto/cam1-0002.png", w / 2, h,
                 std::vector<uint8_t>(static_cast<size_t>(w / 2) * h, 0));
  r = test::run_hv("run -q " + d / "bad.toml");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("the mask is 80x120, camera cam1 is 160x120"), std::string::npos)
      << r.output;
  EXPECT_EQ(test::store_digest(d / "store"), digest);
}

}  // namespace
}  // namespace hv
