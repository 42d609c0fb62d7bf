// Env contract, run against the POSIX and the in-memory implementation.
#include "store/env.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "tests/support/test_support.h"

namespace hv {
namespace {

class EnvTest : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    if (GetParam()) {
      mem_ = new_mem_env();
      env_ = mem_.get();
      dir_ = "/mem";
    } else {
      env_ = Env::posix();
      dir_ = scratch_.path();
    }
    ASSERT_TRUE(env_->create_dirs(dir_).is_ok());
  }
  test::ScratchDir scratch_{"env"};
  std::unique_ptr<Env> mem_;
  Env* env_ = nullptr;
  std::string dir_;
};

TEST_P(EnvTest, WriteSyncReadBack) {
  std::unique_ptr<WritableFile> f;
  ASSERT_TRUE(env_->new_writable_file(join_path(dir_, "a"), false, &f).is_ok());
  ASSERT_TRUE(f->append("hello ").is_ok());
  ASSERT_TRUE(f->append("world").is_ok());
  ASSERT_TRUE(f->sync().is_ok());
  ASSERT_TRUE(f->close().is_ok());
  std::string data;
  ASSERT_TRUE(env_->read_file(join_path(dir_, "a"), &data).is_ok());
  EXPECT_EQ(data, "hello world");
  uint64_t size = 0;
  ASSERT_TRUE(env_->file_size(join_path(dir_, "a"), &size).is_ok());
  EXPECT_EQ(size, 11u);
  std::unique_ptr<RandomAccessFile> r;
  ASSERT_TRUE(env_->new_random_access_file(join_path(dir_, "a"), &r).is_ok());
  ASSERT_TRUE(r->read(6, 5, &data).is_ok());
  EXPECT_EQ(data, "world");
  EXPECT_FALSE(r->read(8, 10, &data).is_ok()) << "a read past the end must fail";
}

TEST_P(EnvTest, AppendModeKeepsContent) {
  std::unique_ptr<WritableFile> f;
  ASSERT_TRUE(env_->new_writable_file(join_path(dir_, "b"), false, &f).is_ok());
  ASSERT_TRUE(f->append("one").is_ok());
  ASSERT_TRUE(f->close().is_ok());
  ASSERT_TRUE(env_->new_writable_file(join_path(dir_, "b"), true, &f).is_ok());
  ASSERT_TRUE(f->append("two").is_ok());
  ASSERT_TRUE(f->close().is_ok());
  std::string data;
  ASSERT_TRUE(env_->read_file(join_path(dir_, "b"), &data).is_ok());
  EXPECT_EQ(data, "onetwo");
}

TEST_P(EnvTest, AtomicWriteRenameListRemove) {
  ASSERT_TRUE(write_file_atomic(env_, join_path(dir_, "CURRENT"), "x\n").is_ok());
  std::vector<std::string> names;
  ASSERT_TRUE(env_->list_dir(dir_, &names).is_ok());
  EXPECT_EQ(names, std::vector<std::string>{"CURRENT"}) << "the temp file must be gone";
  ASSERT_TRUE(env_->rename_file(join_path(dir_, "CURRENT"), join_path(dir_, "C2")).is_ok());
  EXPECT_FALSE(env_->file_exists(join_path(dir_, "CURRENT")));
  EXPECT_TRUE(env_->file_exists(join_path(dir_, "C2")));
  ASSERT_TRUE(env_->remove_file(join_path(dir_, "C2")).is_ok());
  EXPECT_TRUE(env_->remove_file(join_path(dir_, "C2")).is_not_found());
}

TEST_P(EnvTest, SecondLockIsBusyUntilReleased) {
  std::unique_ptr<FileLock> a, b;
  ASSERT_TRUE(env_->lock_file(join_path(dir_, "LOCK"), &a).is_ok());
  EXPECT_TRUE(env_->lock_file(join_path(dir_, "LOCK"), &b).is_busy());
  a.reset();
  EXPECT_TRUE(env_->lock_file(join_path(dir_, "LOCK"), &b).is_ok());
}

INSTANTIATE_TEST_SUITE_P(PosixAndMem, EnvTest, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Mem" : "Posix"; });

}  // namespace
}  // namespace hv
