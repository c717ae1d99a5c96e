// Texture loading and image writing round trips.
#include "evlink/render/image_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::render {
namespace {

TEST(ImageIo, FloatTiffRoundTripsThroughTextureLoading) {
  const auto dir = evlink::testing::temp_dir("image_io");
  std::vector<float> v(12 * 7);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = static_cast<float>(k) / static_cast<float>(v.size());
  write_image(dir / "f.tiff", 12, 7, v);
  const auto tex = load_texture(dir / "f.tiff");
  ASSERT_EQ(tex->width, 12);
  ASSERT_EQ(tex->height, 7);
  for (std::size_t k = 0; k < v.size(); ++k) EXPECT_FLOAT_EQ(tex->reflectance[k], v[k]);
}

TEST(ImageIo, PngIsToneMappedAndEightBitTexturesAreSrgbDecoded) {
  const auto dir = evlink::testing::temp_dir("image_io");
  std::vector<float> v(64 * 32, 2.0f);
  v[5 * 64 + 7] = 2000.0f;  // an LED three decades above the background
  write_image(dir / "f.png", 64, 32, v);
  const auto tex = load_texture(dir / "f.png");
  ASSERT_EQ(tex->width, 64);
  EXPECT_FLOAT_EQ(tex->reflectance[5 * 64 + 7], 1.0f);       // the brightest pixel maps to white
  EXPECT_GT(tex->reflectance[0], 0.0f);                       // the background is visible, not black
  EXPECT_LT(tex->reflectance[0], 0.5f);
}

TEST(ImageIo, LoadsTheScenarioTexture) {
  const auto tex = load_texture(std::filesystem::path(EVLINK_SOURCE_DIR) / "scenarios/textures/brick_wall.png");
  EXPECT_EQ(tex->width, 480);
  EXPECT_EQ(tex->height, 320);
  for (const float r : tex->reflectance) {
    ASSERT_GE(r, 0.0f);
    ASSERT_LE(r, 1.0f);
  }
}

TEST(ImageIo, MissingFilesAreIoErrors) {
  EXPECT_THROW((void)load_texture("/nonexistent/x.png"), IoError);
  std::vector<float> v(4, 1.0f);
  EXPECT_THROW(write_image("/nonexistent/dir/x.png", 2, 2, v), IoError);
  EXPECT_THROW(write_image("/tmp/x.png", 3, 2, v), IoError);
}

}  // namespace
}  // namespace evlink::render
