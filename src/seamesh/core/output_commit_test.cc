#include "seamesh/core/output_commit.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "seamesh/core/atomic_file.h"
#include "seamesh/core/testing.h"

namespace seamesh {
namespace {

namespace fs = std::filesystem;

TEST(OutputCommitDeathTest, AnExitWithNoCommitHappensAtOnce) {
  EXPECT_EXIT(
      {
        exit_when_no_commit(130);
        std::fprintf(stderr, "still running\n");
        std::exit(0);
      },
      ::testing::ExitedWithCode(130), "^$");
}

TEST(OutputCommitDeathTest, AnExitDuringACommitWaitsForItsEnd) {
  EXPECT_EXIT(
      {
        {
          OutputCommit outer;
          {
            OutputCommit inner;
            exit_when_no_commit(130);  // what the signal handler does
            std::fprintf(stderr, "inner commit finished\n");
          }
          std::fprintf(stderr, "outer commit finished\n");
        }
        std::fprintf(stderr, "after the commit\n");
        std::exit(0);
      },
      ::testing::ExitedWithCode(130), "inner commit finished\nouter commit finished\n$");
}

TEST(OutputCommitDeathTest, TheFirstRequestedCodeStands) {
  EXPECT_EXIT(
      {
        {
          OutputCommit c;
          exit_when_no_commit(7);
          exit_when_no_commit(130);
        }
        std::exit(0);
      },
      ::testing::ExitedWithCode(7), "");
}

TEST(CommitStagedFiles, MovesEveryFileReplacingOldOnesAndRemovesTheStaging) {
  const std::string dir = testing::make_temp_dir("commit_staged");
  const std::string staging = dir + "/.staging";
  std::ofstream(dir + "/summary.json") << "old";
  std::ofstream(dir + "/keep.txt") << "not in the set";
  ensure_directory(staging + "/previews");
  std::ofstream(staging + "/summary.json") << "new";
  std::ofstream(staging + "/mesh.ply") << "ply";
  std::ofstream(staging + "/previews/preview_0.png") << "png";
  commit_staged_files(staging, dir);
  auto read = [](const std::string& p) {
    std::ifstream f(p);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  };
  EXPECT_EQ(read(dir + "/summary.json"), "new");
  EXPECT_EQ(read(dir + "/mesh.ply"), "ply");
  EXPECT_EQ(read(dir + "/previews/preview_0.png"), "png");
  EXPECT_EQ(read(dir + "/keep.txt"), "not in the set");
  EXPECT_FALSE(fs::exists(staging));
}

}  // namespace
}  // namespace seamesh
