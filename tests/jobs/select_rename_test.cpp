// ops.select.rename: the selection under its new name with the same bit and samples, in one
// store transaction; a name taken, absent or invalid is refused before anything is written.
#include <gtest/gtest.h>

#include "jobs/job.h"
#include "jobs/runner.h"
#include "tests/support/synth_store.h"

namespace hv {
namespace {

Status run_text(const std::string& dir, const std::string& store, const std::string& steps) {
  const std::string path = dir + "/rename.toml";
  test::write_text(path, "[job]\nstore = \"" + store + "\"\n" + steps);
  Job job;
  HV_RETURN_IF_ERROR(parse_job(path, {}, &job));
  RunOptions ro;
  ro.mem_bytes = size_t{128} << 20;
  ro.journal = dir + "/rename.journal";
  std::remove(ro.journal.c_str());
  RunReport rep;
  return run_job(job, ro, &rep);
}

const char* kSpheres =
    "[[step]]\nop = \"ops.select\"\nname = \"NAME\"\ntool = \"spheres\"\nspheres = [X, 1, -0.6, "
    "0]\nradius = 0.4\n";

std::string spheres(const std::string& name, const std::string& x) {
  std::string t = kSpheres;
  t.replace(t.find("NAME"), 4, name);
  t.replace(t.find("X"), 1, x);
  return t;
}

TEST(SelectRename, RenamesKeepingBitAndSamplesAndRefusesBadNames) {
  test::SynthStore s(test::small_synth(2));
  test::ScratchDir d("rename");
  ASSERT_TRUE(run_text(d.path(), s.store, spheres("a", "-1.1") + spheres("b", "0.5")).is_ok());
  std::unique_ptr<Store> st;
  ASSERT_TRUE(Store::open(Env::posix(), s.store, OpenMode::kReadOnly, 1 << 20, &st).is_ok());
  const SelectionInfo a = st->selections().at("a");
  const uint64_t version = st->version();
  const std::string digest = test::store_digest(s.store);
  st.reset();
  ASSERT_GT(a.count, 0u);

  const char* rename = "[[step]]\nop = \"ops.select.rename\"\nselection = \"a\"\nto = \"figure\"\n";
  ASSERT_TRUE(run_text(d.path(), s.store, rename).is_ok());
  ASSERT_TRUE(Store::open(Env::posix(), s.store, OpenMode::kReadOnly, 1 << 20, &st).is_ok());
  EXPECT_EQ(st->selections().count("a"), 0u);
  ASSERT_EQ(st->selections().count("figure"), 1u);
  EXPECT_EQ(st->selections().at("figure").bit, a.bit);
  EXPECT_EQ(st->selections().at("figure").count, a.count);
  EXPECT_EQ(st->version(), version + 1);
  st.reset();
  EXPECT_EQ(test::store_digest(s.store), digest);  // the samples are untouched

  // A later step of the same job may use the new name.
  EXPECT_TRUE(
      run_text(d.path(), s.store,
               "[[step]]\nop = \"ops.select.rename\"\nselection = \"figure\"\nto = \"fig\"\n"
               "[[step]]\nop = \"edit.delete\"\nselection = \"fig\"\n")
          .is_ok());
  for (const char* bad :
       {"[[step]]\nop = \"ops.select.rename\"\nselection = \"b\"\nto = \"b\"\n",     // taken
        "[[step]]\nop = \"ops.select.rename\"\nselection = \"nope\"\nto = \"c\"\n",  // absent
        "[[step]]\nop = \"ops.select.rename\"\nselection = \"b\"\nto = \"\"\n"}) {   // no name
    const std::string before = test::store_digest(s.store);
    const Status r = run_text(d.path(), s.store, bad);
    EXPECT_TRUE(r.is_invalid_argument()) << bad << r.to_string();
    EXPECT_NE(r.message().find("ops.select.rename"), std::string::npos) << r.to_string();
    EXPECT_EQ(test::store_digest(s.store), before);
  }
}

}  // namespace
}  // namespace hv
