#include "recon/contract/data_paths.h"

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "tests/scoped_env.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(FORCECAP_TEST_TMP) / "data_paths" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(DataPaths, FindsTheSourceTreeModels) {
  EXPECT_TRUE(std::filesystem::is_directory(data_dir() / "models"));
  EXPECT_EQ(model_path("x.csv"), data_dir() / "models" / "x.csv");
}

TEST(DataPaths, MocapDirIsTheSettingElseSharedBesideTheData) {
  {
    ScopedEnv env("FORCECAP_MOCAP_DIR", std::nullopt);
    EXPECT_EQ(mocap_dir(), (data_dir() / ".." / "shared" / "mocap").lexically_normal());
  }
  {
    ScopedEnv env("FORCECAP_MOCAP_DIR", "");  // empty counts as unset
    EXPECT_EQ(mocap_dir(), (data_dir() / ".." / "shared" / "mocap").lexically_normal());
  }
  ScopedEnv env("FORCECAP_MOCAP_DIR", "/somewhere/clips");
  EXPECT_EQ(mocap_dir(), fs::path("/somewhere/clips"));
}

TEST(DataPaths, RequireMocapDirSaysWhereItLookedAndWhatToSet) {
  const fs::path dir = scratch("require");
  {
    ScopedEnv env("FORCECAP_MOCAP_DIR", dir.string());
    EXPECT_EQ(require_mocap_dir(), dir);
  }
  const fs::path missing = dir / "not_here";
  ScopedEnv env("FORCECAP_MOCAP_DIR", missing.string());
  try {
    require_mocap_dir();
    FAIL() << "no error for a missing folder";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("FORCECAP_MOCAP_DIR=" + missing.string()), std::string::npos) << what;
    EXPECT_NE(what.find("docs/mocap.md"), std::string::npos) << what;
    EXPECT_NE(what.find("CC BY-NC 4.0"), std::string::npos) << what;
  }
}

TEST(DataPaths, ResolveClipPath) {
  const fs::path dir = scratch("resolve");
  ScopedEnv env("FORCECAP_MOCAP_DIR", dir.string());
  EXPECT_EQ(resolve_clip_path("/suite", "mocap:bandai2/a.bvh"), dir / "bandai2" / "a.bvh");
  EXPECT_EQ(resolve_clip_path("/suite", "../clips/b.bvh"), fs::path("/suite/../clips/b.bvh"));
  EXPECT_EQ(resolve_clip_path("/suite", "/abs/c.bvh"), fs::path("/abs/c.bvh"));
  // "mocap:" only as a prefix: a file whose name merely contains it is relative
  EXPECT_EQ(resolve_clip_path("/suite", "x_mocap:d.bvh"), fs::path("/suite/x_mocap:d.bvh"));
  // a mocap clip without the folder is the folder's error, not a path that fails later
  ScopedEnv gone("FORCECAP_MOCAP_DIR", (dir / "gone").string());
  EXPECT_THROW(resolve_clip_path("/suite", "mocap:bandai2/a.bvh"), std::runtime_error);
  EXPECT_EQ(resolve_clip_path("/suite", "e.bvh"), fs::path("/suite/e.bvh")) << "relative clips need no folder";
}

}  // namespace
}  // namespace forcecap
