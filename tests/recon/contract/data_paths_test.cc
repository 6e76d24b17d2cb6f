#include "recon/contract/data_paths.h"

#include <gtest/gtest.h>

namespace forcecap {
namespace {

TEST(DataPaths, FindsTheSourceTreeModels) {
  EXPECT_TRUE(std::filesystem::is_directory(data_dir() / "models"));
  EXPECT_EQ(model_path("x.csv"), data_dir() / "models" / "x.csv");
}

}  // namespace
}  // namespace forcecap
