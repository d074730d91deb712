#include "core/util/file_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <stdexcept>

#include "core/util/error.h"
#include "tests/support/full_disk.h"
#include "tests/support/temp_dir.h"

namespace hair4d {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

int CountEntries(const fs::path& dir) {
  int n = 0;
  for (fs::recursive_directory_iterator it(dir), end; it != end; ++it) ++n;
  return n;
}

void Touch(const fs::path& path) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << "x";
}

TEST(FrameFileName, SixDigitsZeroPadded) {
  EXPECT_EQ(FrameFileName(7, ".png"), "000007.png");
  EXPECT_EQ(FrameFileName(0, ".exr"), "000000.exr");
  EXPECT_EQ(FrameFileName(999999, ".vtp"), "999999.vtp");
  EXPECT_EQ(FrameFileName(1234567, ".png"), "1234567.png");  // wider, never truncated
  EXPECT_EQ(FrameFileName(42, ""), "000042");
}

TEST(TemporarySibling, SameFolderKeepsExtensionAndIsUnique) {
  const fs::path final_path = "/some/out/depth/000003.exr";
  const fs::path a = TemporarySibling(final_path);
  const fs::path b = TemporarySibling(final_path);
  EXPECT_EQ(a.parent_path(), final_path.parent_path());
  EXPECT_EQ(a.extension(), ".exr");
  EXPECT_NE(a.filename().string().find("000003.tmp-"), std::string::npos) << a;
  EXPECT_NE(a, b);
}

TEST(WriteFileAtomically, WritesAndOverwritesWithoutLeftovers) {
  TempDir dir;
  const fs::path path = dir / "out" / "a.txt";
  WriteFileAtomically(path, std::string("first\0binary", 12));
  EXPECT_EQ(ReadFile(path), std::string("first\0binary", 12));
  WriteFileAtomically(path, "second");
  EXPECT_EQ(ReadFile(path), "second");
  EXPECT_EQ(CountEntries(dir.path()), 2);  // folder "out" and the file
}

TEST(WriteFileAtomically, ParentIsAFileGivesIoErrorNamingIt) {
  TempDir dir;
  Touch(dir / "blocker");
  try {
    WriteFileAtomically(dir / "blocker" / "a.txt", "x");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.subject(), (dir / "blocker").string());
    EXPECT_EQ(std::string(e.what()).rfind((dir / "blocker").string() + ": ", 0), 0u);
  }
}

TEST(WriteFileAtomically, FullDiskGivesIoErrorAndKeepsExistingFile) {
  TempDir dir;
  testing::FullDisk disk(dir / "disk", 64 * 1024);
  if (!disk.mounted()) GTEST_SKIP() << disk.reason();
  const fs::path path = disk.path() / "report.json";
  WriteFileAtomically(path, "old content");
  try {
    WriteFileAtomically(path, std::string(200 * 1024, 'y'));
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.subject(), path.string());
    EXPECT_NE(e.reason().find("No space left on device"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFile(path), "old content");
  EXPECT_EQ(CountEntries(disk.path()), 1);
}

TEST(WriteAtomically, WriterFailureRemovesTemporaryAndNamesFinalPath) {
  TempDir dir;
  const fs::path path = dir / "map.exr";
  WriteFileAtomically(path, "old");
  fs::path seen_tmp;
  try {
    WriteAtomically(path, [&](const fs::path& tmp) {
      seen_tmp = tmp;
      std::ofstream(tmp) << "partial";
      throw FormatError(tmp.string(), "encoder refused");
    });
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": encoder refused");
  }
  EXPECT_FALSE(fs::exists(seen_tmp));
  EXPECT_EQ(ReadFile(path), "old");
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

TEST(WriteAtomically, ForeignExceptionIsReportedAsIoError) {
  TempDir dir;
  const fs::path path = dir / "a.vtp";
  try {
    WriteAtomically(path, [](const fs::path&) { throw std::runtime_error("boom"); });
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": cannot write: boom");
  }
}

TEST(WriteAtomically, WriterThatProducesNoFileIsAnError) {
  TempDir dir;
  const fs::path path = dir / "a.vtp";
  try {
    WriteAtomically(path, [](const fs::path&) {});
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": writer produced no file");
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(WriteAtomically, RelativePathInCurrentFolder) {
  TempDir dir;
  const fs::path old_cwd = fs::current_path();
  fs::current_path(dir.path());
  WriteFileAtomically("plain.txt", "ok");
  fs::current_path(old_cwd);
  EXPECT_EQ(ReadFile(dir / "plain.txt"), "ok");
}

TEST(EnsureWritableDirectory, CreatesParentsAndRejectsFiles) {
  TempDir dir;
  EnsureWritableDirectory(dir / "a" / "b" / "c");
  EXPECT_TRUE(fs::is_directory(dir / "a" / "b" / "c"));
  Touch(dir / "file");
  try {
    EnsureWritableDirectory(dir / "file");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.subject(), (dir / "file").string());
    EXPECT_NE(e.reason().find("cannot create folder"), std::string::npos) << e.what();
  }
}

TEST(ReadFile, MissingFileIsIoErrorNamingIt) {
  TempDir dir;
  try {
    ReadFile(dir / "none.txt");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "none.txt").string() + ": file does not exist");
  }
}

TEST(RemoveTemporaryLeftovers, RemovesOnlyTemporariesIncludingSubfolders) {
  TempDir dir;
  Touch(dir / "depth" / "cam0" / "000001.exr");
  Touch(dir / "depth" / "cam0" / "000002.tmp-123-0.exr");
  Touch(dir / "meshes" / "000001.tmp-9-4.vtp");
  Touch(dir / "run.tmp-1-1.json");
  Touch(dir / "run.json");
  EXPECT_EQ(RemoveTemporaryLeftovers(dir.path()), 3);
  EXPECT_TRUE(fs::exists(dir / "depth" / "cam0" / "000001.exr"));
  EXPECT_TRUE(fs::exists(dir / "run.json"));
  EXPECT_FALSE(fs::exists(dir / "run.tmp-1-1.json"));
  EXPECT_EQ(RemoveTemporaryLeftovers(dir.path()), 0);
  EXPECT_EQ(RemoveTemporaryLeftovers(dir / "missing"), 0);
}

}  // namespace
}  // namespace hair4d
