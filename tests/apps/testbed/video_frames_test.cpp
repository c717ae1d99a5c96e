// Frames from an image directory: DN → lux mapping, name order, timing, bad input.
#include "evlink/testbed/video_frames.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "evlink/core/error.hpp"
#include "testing/shared_data.hpp"

namespace evlink::testbed {
namespace {

namespace fs = std::filesystem;

// A binary 8-bit PGM (P5) of w×h pixels, value(x, y).
template <typename F>
void write_pgm(const fs::path& p, int w, int h, F value) {
  std::ofstream out(p, std::ios::binary);
  out << "P5\n" << w << ' ' << h << "\n255\n";
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) out.put(static_cast<char>(value(x, y)));
  }
}

TEST(VideoFrames, DirectoryFramesAreLinearisedScaledAndTimed) {
  const fs::path dir = evlink::testing::temp_dir("frames");
  write_pgm(dir / "b.pgm", 4, 3, [](int x, int) { return 64 * x; });
  write_pgm(dir / "a.pgm", 4, 3, [](int, int) { return 255; });
  write_pgm(dir / "c.pgm", 4, 3, [](int, int) { return 0; });
  { std::ofstream(dir / "notes.txt") << "not a frame"; }
  FrameInputConfig cfg;
  cfg.fps = 250.0;
  cfg.full_scale_lux = 2000.0;
  cfg.gamma = 2.0;
  auto r = FrameReader::open_directory(dir, cfg);
  EXPECT_EQ(r->geometry().width, 4);
  EXPECT_EQ(r->geometry().height, 3);
  std::vector<float> lux;
  double t = -1.0;
  ASSERT_TRUE(r->next(lux, t));  // a.pgm: white
  EXPECT_DOUBLE_EQ(t, 0.0);
  ASSERT_EQ(lux.size(), 12u);
  EXPECT_FLOAT_EQ(lux[5], 2000.0F);
  ASSERT_TRUE(r->next(lux, t));  // b.pgm: a ramp
  EXPECT_DOUBLE_EQ(t, 4000.0);
  for (int x = 0; x < 4; ++x) {
    EXPECT_NEAR(lux[static_cast<std::size_t>(x)], 2000.0 * std::pow(64.0 * x / 255.0, 2.0), 1e-2) << x;
  }
  ASSERT_TRUE(r->next(lux, t));
  EXPECT_FLOAT_EQ(lux[0], 0.0F);
  EXPECT_FALSE(r->next(lux, t));
  EXPECT_EQ(r->delivered(), 3u);
}

TEST(VideoFrames, MaxFramesStopsEarly) {
  const fs::path dir = evlink::testing::temp_dir("frames_max");
  for (int i = 0; i < 5; ++i) {
    // (std::string += rather than "f" + …: GCC 12 warns falsely on that operator+ at -O3.)
    std::string name = "f";
    name += std::to_string(i);
    name += ".pgm";
    write_pgm(dir / name, 2, 2, [](int, int) { return 9; });
  }
  FrameInputConfig cfg;
  cfg.fps = 30.0;
  cfg.max_frames = 2;
  auto r = FrameReader::open_directory(dir, cfg);
  std::vector<float> lux;
  double t = 0.0;
  EXPECT_TRUE(r->next(lux, t));
  EXPECT_TRUE(r->next(lux, t));
  EXPECT_NEAR(t, 1e6 / 30.0, 1e-9);
  EXPECT_FALSE(r->next(lux, t));
}

TEST(VideoFrames, BadInputIsATypedError) {
  const fs::path dir = evlink::testing::temp_dir("frames_bad");
  FrameInputConfig cfg;
  EXPECT_THROW((void)FrameReader::open_directory(dir, cfg), ConfigError) << "no fps";
  cfg.fps = 10.0;
  EXPECT_THROW((void)FrameReader::open_directory(dir, cfg), IoError) << "no frames";
  EXPECT_THROW((void)FrameReader::open_directory(dir / "missing", cfg), IoError);
  EXPECT_THROW((void)FrameReader::open_video(dir / "missing.mp4", cfg), IoError);
  write_pgm(dir / "a.pgm", 4, 4, [](int, int) { return 1; });
  write_pgm(dir / "b.pgm", 5, 4, [](int, int) { return 1; });
  auto r = FrameReader::open_directory(dir, cfg);
  std::vector<float> lux;
  double t = 0.0;
  EXPECT_TRUE(r->next(lux, t));
  EXPECT_THROW((void)r->next(lux, t), IoError) << "size change";
  cfg.gamma = 0.0;
  EXPECT_THROW((void)FrameReader::open_directory(dir, cfg), ConfigError);
}

}  // namespace
}  // namespace evlink::testbed
