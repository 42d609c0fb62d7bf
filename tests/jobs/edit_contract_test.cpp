// The edit contract (docs/reliability.md, promise 10): for
// every store-writing operator, run as a job step on a store holding the edited selection,
// two other named selections (one overlapping it) and samples outside all of them, exactly
// the samples the operator documents change; every other sample is bit-identical (ids
// included), every other selection keeps its members and its count; the source of a cut
// or copy and the destination of a paste change only as documented; and a cut followed by
// a paste of its clipboard at the same place gives back the original samples.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "ingest/synth/synth.h"
#include "jobs/runner.h"
#include "ops/select.h"
#include "ops/slice.h"
#include "ops/slice_reader.h"
#include "tests/support/store_builder.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

namespace fs = std::filesystem;

using Samples = std::map<uint64_t, Hypersurfel>;  // by id

bool same_bytes(const Hypersurfel& a, const Hypersurfel& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// A sample's content without what an edit documents it may give anew (id, selection
// bits, object): what a cut and a paste at the same place must give back.
std::string content(Hypersurfel h) {
  h.id = 0;
  h.selection = 0;
  h.object = 0;
  return std::string(reinterpret_cast<const char*>(&h), sizeof h);
}

struct StoreState {
  Samples samples;
  std::map<std::string, SelectionInfo> selections;
  std::string digest;
};

StoreState read_state(const std::string& path) {
  StoreState st;
  std::unique_ptr<Store> s;
  const Status o = Store::open(Env::posix(), path, OpenMode::kReadOnly, 64 << 20, &s);
  EXPECT_TRUE(o.is_ok()) << o.to_string();
  if (!o.is_ok()) return st;
  for (const Hypersurfel& h : test::all_surfels(*s)) {
    EXPECT_TRUE(st.samples.emplace(h.id, h).second) << path << ": sample id " << h.id << " twice";
  }
  st.selections = s->selections();
  st.digest = test::store_digest(path);
  return st;
}

uint32_t bit_of(const StoreState& s, const std::string& name) {
  auto it = s.selections.find(name);
  EXPECT_NE(it, s.selections.end()) << "no selection " << name;
  return it == s.selections.end() ? 0 : 1u << it->second.bit;
}

std::set<uint64_t> members(const StoreState& s, const std::string& name) {
  const uint32_t bit = bit_of(s, name);
  std::set<uint64_t> ids;
  for (const auto& [id, h] : s.samples) {
    if (h.selection & bit) ids.insert(id);
  }
  return ids;
}

// Every selection's recorded count is its members' number.
void expect_counts_true(const StoreState& s, const std::string& what) {
  for (const auto& [name, info] : s.selections) {
    EXPECT_EQ(info.count, members(s, name).size()) << what << ": selection '" << name << "' count";
  }
}

// The samples of `before` that are not in `changed` are in `after`, bit for bit.
void expect_untouched(const StoreState& before, const StoreState& after,
                      const std::set<uint64_t>& changed, const std::string& what) {
  size_t missing = 0, differ = 0;
  for (const auto& [id, h] : before.samples) {
    if (changed.count(id)) continue;
    auto it = after.samples.find(id);
    if (it == after.samples.end()) {
      ++missing;
    } else if (!same_bytes(it->second, h)) {
      ++differ;
    }
  }
  EXPECT_EQ(missing, 0u) << what << ": samples outside the edit went missing";
  EXPECT_EQ(differ, 0u) << what << ": samples outside the edit changed";
}

// The selection table is the same (names and bits), each count moved by `delta`.
void expect_table(const StoreState& before, const StoreState& after,
                  const std::map<std::string, int64_t>& delta, const std::set<std::string>& added,
                  const std::string& what) {
  for (const auto& [name, info] : before.selections) {
    auto it = after.selections.find(name);
    ASSERT_NE(it, after.selections.end()) << what << ": selection '" << name << "' lost";
    EXPECT_EQ(it->second.bit, info.bit) << what << ": selection '" << name << "' bit";
    const int64_t d = delta.count(name) ? delta.at(name) : 0;
    EXPECT_EQ(static_cast<int64_t>(it->second.count), static_cast<int64_t>(info.count) + d)
        << what << ": selection '" << name << "' count";
  }
  for (const auto& [name, info] : after.selections) {
    EXPECT_TRUE(before.selections.count(name) || added.count(name))
        << what << ": new selection '" << name << "'";
  }
  expect_counts_true(after, what);
}

// The samples of `after` not in `before`: made by the edit.
std::vector<Hypersurfel> added_samples(const StoreState& before, const StoreState& after) {
  std::vector<Hypersurfel> out;
  for (const auto& [id, h] : after.samples) {
    if (!before.samples.count(id)) out.push_back(h);
  }
  return out;
}

std::multiset<std::string> contents_of(const StoreState& s, const std::set<uint64_t>& ids) {
  std::multiset<std::string> out;
  for (uint64_t id : ids) out.insert(content(s.samples.at(id)));
  return out;
}

std::string vec3(const Eigen::Vector3d& v) {
  return std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z());
}

class EditContract : public ::testing::Test {
 protected:
  // One base store for every test: a synthetic capture with the selections 'fig' (the
  // walking figure), 'near' (a sphere beside it that takes part of it: the overlap) and
  // 'ball'; the walls, floor and table lie outside all three.
  struct Base {
    test::SynthStore synth{test::synth_options(2, 96, 72, 4)};
    test::ScratchDir dir{"editcontract"};
    std::string store = dir / "base";
    std::string fig_centres, bg_centres, ball_centres;
    Eigen::Vector3d fig_lo = Eigen::Vector3d::Constant(1e9),
                    fig_hi = Eigen::Vector3d::Constant(-1e9);
    Base() {
      fs::copy(synth.store, store, fs::copy_options::recursive);
      std::unique_ptr<Store> s;
      EXPECT_TRUE(Store::open(Env::posix(), store, OpenMode::kReadOnly, 64 << 20, &s).is_ok());
      for (int f = 0; f < 4; ++f) {
        std::vector<Hypersurfel> v;
        EXPECT_TRUE(
            read_slice_surfels(*s, Hyperslice::time_range(f, f, synth.capture.fps), &v, nullptr)
                .is_ok());
        Eigen::Vector3d cf = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
        int nf = 0, nb = 0;
        for (const Hypersurfel& h : v) {
          const Eigen::Vector3d p(h.position[0], h.position[1], h.position[2]);
          if (h.label == kSynthFigure) {
            cf += p, ++nf;
            fig_lo = fig_lo.cwiseMin(p);
            fig_hi = fig_hi.cwiseMax(p);
          }
          if (h.label == kSynthBall) cb += p, ++nb;
        }
        EXPECT_GT(nf, 100);
        EXPECT_GT(nb, 10);
        cf /= nf;
        cb /= std::max(nb, 1);
        const std::string fr = ", " + std::to_string(f);
        fig_centres += (f ? ", " : "") + vec3(cf) + fr;
        bg_centres += (f ? ", " : "") + vec3(Eigen::Vector3d(cf.x() + 0.25, 0.0, cf.z())) +
                      fr;  // the floor beside it
        ball_centres += (f ? ", " : "") + vec3(cb) + fr;
      }
      s.reset();
      // 'near' is centred 0.5 m beside and 0.6 m below the figure's centre with radius
      // 0.6: it takes the figure's near leg and some floor.
      const std::string near = shifted(fig_centres, 0.5, -0.6);
      test::write_text(dir / "base.toml",
                       "[job]\nstore = \"" + store +
                           "\"\n\n"
                           "[[step]]\nop = \"ops.select\"\nname = \"fig\"\ntool = "
                           "\"spheres\"\nradius = 0.5\nspheres = [" +
                           fig_centres +
                           "]\n\n"
                           "[[step]]\nop = \"ops.select\"\nname = \"near\"\ntool = "
                           "\"spheres\"\nradius = 0.6\nspheres = [" +
                           near +
                           "]\n\n"
                           "[[step]]\nop = \"ops.select\"\nname = \"ball\"\ntool = "
                           "\"spheres\"\nradius = 0.3\nspheres = [" +
                           ball_centres + "]\n");
      const test::RunResult r = test::run_hv("run -q " + dir / "base.toml");
      EXPECT_EQ(r.exit_code, 0) << r.output;
      // A second store to paste from.
      fs::copy(synth.store, dir / "other", fs::copy_options::recursive);
    }
    // The sphere list with each centre moved by (dx, dy, 0).
    static std::string shifted(const std::string& list, double dx, double dy) {
      std::vector<double> v;
      for (size_t i = 0; i < list.size();) {
        size_t used = 0;
        v.push_back(std::stod(list.substr(i), &used));
        i += used;
        while (i < list.size() && (list[i] == ',' || list[i] == ' ')) ++i;
      }
      std::string out;
      for (size_t k = 0; k + 3 < v.size(); k += 4) {
        out += (k ? ", " : "") + std::to_string(v[k] + dx) + ", " + std::to_string(v[k + 1] + dy) +
               ", " + std::to_string(v[k + 2]) + ", " + std::to_string(static_cast<int>(v[k + 3]));
      }
      return out;
    }
  };
  static Base& base() {
    static Base* b = new Base;
    return *b;
  }

  test::ScratchDir d_{"editcase"};
  std::string store_ = d_ / "st";
  StoreState before_;

  void SetUp() override {
    fs::copy(base().store, store_, fs::copy_options::recursive);
    before_ = read_state(store_);
    // The fixture is what the contract needs: overlapping and disjoint selections, and
    // samples outside every one.
    const auto fig = members(before_, "fig"), near = members(before_, "near"),
               ball = members(before_, "ball");
    size_t overlap = 0, outside = 0;
    for (uint64_t id : fig) overlap += near.count(id);
    for (const auto& [id, h] : before_.samples) outside += h.selection == 0;
    ASSERT_GT(fig.size(), 1000u);
    ASSERT_GT(overlap, 50u);
    ASSERT_LT(overlap, fig.size());
    ASSERT_GT(near.size(), overlap + 50);
    ASSERT_GT(ball.size(), 20u);
    ASSERT_GT(outside, 10000u);
    expect_counts_true(before_, "base");
  }

  // Runs a job of `steps` on the test's store; returns hv's exit code.
  int run(const std::string& steps) {
    test::write_text(d_ / "j.toml", "[job]\nstore = \"" + store_ + "\"\n\n" + steps);
    const test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
    EXPECT_EQ(r.exit_code, 0) << steps << r.output;
    return r.exit_code;
  }
};

// Delete: exactly the selection's samples go; the overlapping selection loses just those.
TEST_F(EditContract, DeleteRemovesTheSelectionAndNothingElse) {
  ASSERT_EQ(run("[[step]]\nop = \"edit.delete\"\nselection = \"fig\"\n"), 0);
  const StoreState after = read_state(store_);
  const auto fig = members(before_, "fig");
  expect_untouched(before_, after, fig, "delete");
  for (uint64_t id : fig)
    EXPECT_FALSE(after.samples.count(id)) << "deleted sample " << id << " still there";
  EXPECT_EQ(after.samples.size(), before_.samples.size() - fig.size());
  int64_t overlap = 0;
  for (uint64_t id : members(before_, "near")) overlap += fig.count(id);
  expect_table(before_, after, {{"fig", -static_cast<int64_t>(fig.size())}, {"near", -overlap}}, {},
               "delete");
}

// Cut: the store loses exactly the selection (as a delete); the clipboard holds exactly it;
// pasting the clipboard back at the same place gives back the original samples.
TEST_F(EditContract, CutIsADeleteIntoAClipboardAndPastingItBackRestoresTheSamples) {
  ASSERT_EQ(run("[[step]]\nop = \"edit.cut\"\nselection = \"fig\"\nclipboard = \"actor\"\n"), 0);
  const StoreState after = read_state(store_);
  const auto fig = members(before_, "fig");
  expect_untouched(before_, after, fig, "cut");
  EXPECT_EQ(after.samples.size(), before_.samples.size() - fig.size())
      << "the cut took more than its selection";
  int64_t overlap = 0;
  for (uint64_t id : members(before_, "near")) overlap += fig.count(id);
  expect_table(before_, after, {{"fig", -static_cast<int64_t>(fig.size())}, {"near", -overlap}}, {},
               "cut");
  // The clipboard: the selection's samples, content for content.
  const StoreState clip = read_state(store_ + "/clipboard/actor");
  std::multiset<std::string> got;
  for (const auto& [id, h] : clip.samples) got.insert(content(h));
  EXPECT_TRUE(got == contents_of(before_, fig))
      << "the clipboard holds " << clip.samples.size() << " samples, the "
      << "selection " << fig.size();

  // Paste it back where it was: the store's samples are the original ones again.
  ASSERT_EQ(run("[[step]]\nop = \"edit.paste\"\nclipboard = \"actor\"\nselect_as = \"fig\"\n"), 0);
  const StoreState back = read_state(store_);
  std::multiset<std::string> orig, now;
  for (const auto& [id, h] : before_.samples) orig.insert(content(h));
  for (const auto& [id, h] : back.samples) now.insert(content(h));
  EXPECT_EQ(now.size(), orig.size());
  EXPECT_TRUE(now == orig) << "cut + paste at the same place changed samples";
  expect_untouched(before_, back, fig, "cut + paste");
  EXPECT_EQ(members(back, "fig").size(), fig.size()) << "the pasted samples form 'fig' again";
  expect_counts_true(back, "cut + paste");
}

// Copy: the store does not change at all; the clipboard holds the selection.
TEST_F(EditContract, CopyLeavesTheStoreBitIdenticalAndFillsTheClipboard) {
  ASSERT_EQ(run("[[step]]\nop = \"edit.copy\"\nselection = \"near\"\nclipboard = \"c\"\n"), 0);
  const StoreState after = read_state(store_);
  EXPECT_EQ(after.digest, before_.digest);
  expect_untouched(before_, after, {}, "copy");
  expect_table(before_, after, {}, {}, "copy");
  const StoreState clip = read_state(store_ + "/clipboard/c");
  std::multiset<std::string> got;
  for (const auto& [id, h] : clip.samples) got.insert(content(h));
  EXPECT_TRUE(got == contents_of(before_, members(before_, "near")));
  // A second copy into the same clipboard replaces what it held.
  ASSERT_EQ(run("[[step]]\nop = \"edit.copy\"\nselection = \"ball\"\nclipboard = \"c\"\n"), 0);
  EXPECT_EQ(read_state(store_ + "/clipboard/c").samples.size(), members(before_, "ball").size());
  EXPECT_EQ(read_state(store_).digest, before_.digest);
}

// Paste from another store: the destination gains exactly the source's selection, moved
// by the map, in select_as alone; the source store does not change.
TEST_F(EditContract, PasteFromAnotherStoreAddsExactlyItsSamplesAndLeavesTheSourceAsItWas) {
  const std::string other = base().dir / "other";
  const std::string other_digest = test::store_digest(other);
  const uint64_t other_samples = test::store_hypersurfels(other);
  ASSERT_EQ(run("[[step]]\nop = \"edit.paste\"\nfrom = \"" + other +
                "\"\nselect_as = \"pasted\"\n"
                "translate = [0, 0, 0.25]\n"),
            0);
  const StoreState after = read_state(store_);
  expect_untouched(before_, after, {}, "paste");
  const auto added = added_samples(before_, after);
  EXPECT_EQ(added.size(), other_samples);
  const uint32_t bit = bit_of(after, "pasted");
  for (const Hypersurfel& h : added) {
    EXPECT_EQ(h.selection, bit);
    EXPECT_NE(h.id & kIdMadeByEdit, 0u);
  }
  expect_table(before_, after, {}, {"pasted"}, "paste");
  EXPECT_EQ(test::store_digest(other), other_digest) << "the paste changed its source";
}

// Clone: every original stays bit for bit; the copies are the selection moved by the map,
// with new ids, in select_as alone.
TEST_F(EditContract, CloneAddsMovedCopiesAndChangesNoOriginal) {
  ASSERT_EQ(run("[[step]]\nop = \"edit.clone\"\nselection = \"fig\"\nselect_as = "
                "\"twin\"\ntranslate = [0.5, 0, 0]\n"),
            0);
  const StoreState after = read_state(store_);
  expect_untouched(before_, after, {}, "clone");
  const auto added = added_samples(before_, after);
  const auto fig = members(before_, "fig");
  ASSERT_EQ(added.size(), fig.size());
  std::multiset<std::tuple<float, float, float>> want, got;
  for (uint64_t id : fig) {
    const Hypersurfel& h = before_.samples.at(id);
    want.insert({h.position[0] + 0.5f, h.position[1], h.position[2]});
  }
  const uint32_t twin = bit_of(after, "twin");
  for (const Hypersurfel& h : added) {
    got.insert({h.position[0], h.position[1], h.position[2]});
    EXPECT_EQ(h.selection, twin);
  }
  EXPECT_TRUE(got == want) << "the copies are not the selection moved by 0.5 m along x";
  expect_table(before_, after, {}, {"twin"}, "clone");
}

// Transform: the selection's samples keep their ids and selections and move by the map;
// nothing else changes.
TEST_F(EditContract, TransformMovesTheSelectionAloneAndKeepsItsIds) {
  ASSERT_EQ(
      run("[[step]]\nop = \"edit.transform\"\nselection = \"ball\"\ntranslate = [0, 0.1, 0]\n"), 0);
  const StoreState after = read_state(store_);
  const auto ball = members(before_, "ball");
  expect_untouched(before_, after, ball, "transform");
  EXPECT_EQ(after.samples.size(), before_.samples.size());
  for (uint64_t id : ball) {
    auto it = after.samples.find(id);
    ASSERT_NE(it, after.samples.end()) << "moved sample " << id << " lost its id";
    const Hypersurfel& a = before_.samples.at(id);
    const Hypersurfel& b = it->second;
    EXPECT_EQ(b.selection, a.selection);
    EXPECT_EQ(std::memcmp(a.colour, b.colour, 3), 0);
    EXPECT_NEAR(b.position[1], a.position[1] + 0.1f, 1e-5);
    EXPECT_EQ(b.position[0], a.position[0]);
    EXPECT_EQ(b.t, a.t);
  }
  expect_table(before_, after, {}, {}, "transform");
}

// ops.select and the graph cut: only the named selection's bit changes, on any sample.
TEST_F(EditContract, SelectAndGraphCutChangeOnlyTheirOwnBit) {
  for (const std::string& step :
       {std::string("[[step]]\nop = \"ops.select\"\nname = \"ball\"\ntool = \"spheres\"\nradius = "
                    "0.6\nspheres = [" +
                    base().fig_centres + "]\n"),
        "[[step]]\nop = \"ops.select.graphcut\"\nname = \"near\"\nradius = 0.12\nr_intra = "
        "0.06\nr_inter = 0.1\n"
        "roi = [" +
            vec3(base().fig_lo - Eigen::Vector3d::Constant(0.3)) + ", " +
            vec3(base().fig_hi + Eigen::Vector3d::Constant(0.3)) + "]\nobject = [" +
            base().fig_centres + "]\nbackground = [" + base().bg_centres + "]\n"}) {
    fs::remove_all(store_);
    fs::copy(base().store, store_, fs::copy_options::recursive);
    ASSERT_EQ(run(step), 0);
    const StoreState after = read_state(store_);
    const std::string name = step.find("\"ball\"") != std::string::npos ? "ball" : "near";
    const uint32_t bit = bit_of(before_, name);
    ASSERT_EQ(after.samples.size(), before_.samples.size()) << step;
    size_t changed = 0;
    for (const auto& [id, h] : before_.samples) {
      auto it = after.samples.find(id);
      ASSERT_NE(it, after.samples.end());
      Hypersurfel a = h, b = it->second;
      changed += (a.selection & bit) != (b.selection & bit);
      a.selection &= ~bit;
      b.selection &= ~bit;
      EXPECT_TRUE(same_bytes(a, b))
          << step << ": sample " << id << " changed beyond its '" << name << "' bit";
      if (!same_bytes(a, b)) break;
    }
    EXPECT_GT(changed, 100u) << step << ": the step should have changed its selection";
    const auto others = [&](const StoreState& s) {
      std::map<std::string, std::set<uint64_t>> m;
      for (const auto& [n, info] : s.selections) {
        if (n != name) m[n] = members(s, n);
      }
      return m;
    };
    EXPECT_TRUE(others(before_) == others(after)) << step << ": another selection changed";
    expect_counts_true(after, step);
  }
}

void write_png(const std::string& path, int w, int h, int seed) {
  std::vector<uint8_t> px(static_cast<size_t>(w) * h * 3);
  for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<uint8_t>((i * 7 + seed * 31) % 251);
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
  out->close();
}

// Each composite step inserts its own samples, in select_as alone, and changes nothing
// that was there.
TEST_F(EditContract, CompositeStepsOnlyAddTheirOwnSamples) {
  write_png(d_ / "img.png", 16, 12, 1);
  fs::create_directories(d_ / "v");
  for (int i = 0; i < 2; ++i) write_png(d_ / ("v/f-" + std::to_string(i) + ".png"), 16, 12, i);
  test::write_text(d_ / "tri.obj", "v -0.3 0.5 -1\nv 0.3 0.5 -1\nv 0 0.9 -1\nf 1 2 3\n");
  const std::string quad =
      "centre = [0, 1, -1.5]\nnormal = [0, 0, 1]\nsize = [0.6, 0.45]\nspacing = 0.02\n";
  for (const std::string& step :
       {"[[step]]\nop = \"composite.image\"\nimage = \"" + d_ / "img.png" + "\"\n" + quad +
            "select_as = \"poster\"\n",
        "[[step]]\nop = \"composite.video\"\nvideo = \"" + d_ / "v/f-{frame}.png" + "\"\n" + quad +
            "select_as = \"poster\"\n",
        "[[step]]\nop = \"composite.mesh\"\nmesh = \"" + d_ / "tri.obj" +
            "\"\nspacing = 0.02\nselect_as = \"poster\"\n"}) {
    fs::remove_all(store_);
    fs::copy(base().store, store_, fs::copy_options::recursive);
    ASSERT_EQ(run(step), 0);
    const StoreState after = read_state(store_);
    expect_untouched(before_, after, {}, step);
    const auto added = added_samples(before_, after);
    EXPECT_GT(added.size(), 50u) << step;
    const uint32_t bit = bit_of(after, "poster");
    for (const Hypersurfel& h : added) {
      EXPECT_EQ(h.selection, bit) << step;
      EXPECT_NE(h.id & kIdMadeByEdit, 0u) << step;
      if (h.selection != bit) break;
    }
    expect_table(before_, after, {}, {"poster"}, step);
  }
}

// Names with quotes, backslashes, non-ASCII and 255 bytes round-trip exactly through the
// store (the manifest, hv info --json, hv log); control characters, 256 bytes and broken
// UTF-8 are refused before anything is written.
TEST_F(EditContract, SelectionNamesRoundTripOrAreRefusedBeforeAnythingIsWritten) {
  const std::string names[] = {"say \"hi\"", "back\\slash", "Grüße 日本", std::string(255, 'n'),
                               "a'b{c}[d]"};
  for (const std::string& name : names) {
    // The name as a TOML basic string.
    std::string toml;
    for (char c : name) toml += c == '"' || c == '\\' ? std::string("\\") + c : std::string(1, c);
    fs::remove_all(store_);
    fs::copy(base().store, store_, fs::copy_options::recursive);
    ASSERT_EQ(run("[[step]]\nop = \"edit.clone\"\nselection = \"ball\"\nselect_as = \"" + toml +
                  "\"\ntranslate = [0, 0, 0.3]\n\n[[step]]\nop = \"edit.delete\"\nselection = \"" +
                  toml + "\"\n"),
              0);
    const StoreState after = read_state(store_);  // the manifest reads back
    ASSERT_TRUE(after.selections.count(name)) << name;
    EXPECT_EQ(after.selections.at(name).count, 0u);
    EXPECT_EQ(after.digest, before_.digest)
        << "clone then delete of the clone gives the store back";
    const test::RunResult info = test::run_hv("info --json " + store_);
    EXPECT_EQ(info.exit_code, 0) << info.output;
    EXPECT_EQ(test::run_hv("log " + store_).exit_code, 0);
    EXPECT_EQ(test::run_hv("check " + store_).exit_code, 0);
  }
  for (const auto& [toml, why] :
       std::vector<std::pair<std::string, std::string>>{{"a\\nb", "control character"},
                                                        {std::string(256, 'x'), "256 bytes long"},
                                                        {"", "it is empty"},
                                                        {"tab\\there", "control character"}}) {
    fs::remove_all(store_);
    fs::copy(base().store, store_, fs::copy_options::recursive);
    test::write_text(d_ / "j.toml",
                     "[job]\nstore = \"" + store_ +
                         "\"\n\n[[step]]\nop = \"ops.select\"\nname = \"" + toml +
                         "\"\ntool = \"spheres\"\nradius = 0.3\nspheres = [0, 0, 0, 0]\n");
    const test::RunResult r = test::run_hv("run -q " + d_ / "j.toml");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("option 'name'"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(why), std::string::npos) << r.output;
    EXPECT_LT(r.output.size(), 600u) << "one short line: " << r.output;
    EXPECT_EQ(read_state(store_).digest, before_.digest);
    std::unique_ptr<Store> s;
    ASSERT_TRUE(Store::open(Env::posix(), store_, OpenMode::kReadOnly, 1 << 20, &s).is_ok());
    EXPECT_EQ(s->version(), 4u) << "nothing committed";
    EXPECT_FALSE(s->summary().has_pending) << "nothing begun";
  }
}

}  // namespace
}  // namespace hv
