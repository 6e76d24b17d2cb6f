// The C3D writer against the C3D user guide's layout (header words, the parameter section's first
// bytes, the group and parameter records walked by an independent reader written here), the round
// trip through forcecap's reader, and the type-2 force plates' COP by the guide's formula against
// the session's COP.
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "recon/contract/board_geometry.h"
#include "recon/export/c3d.h"
#include "recon/export/c3d_export.h"
#include "tests/recon/export/export_fixture.h"

namespace forcecap {
namespace {

using testing::exported_session;

int word(const std::string& b, int w) {  // 1-based 16-bit word, little-endian
  const auto* p = reinterpret_cast<const std::uint8_t*>(b.data()) + 2 * (w - 1);
  return p[0] | (p[1] << 8);
}
float real(const std::string& b, std::size_t at) {
  float f;
  std::memcpy(&f, b.data() + at, 4);  // the test machine is little-endian, as the file
  return f;
}

const std::string& c3d_file_bytes() {
  static const std::string bytes = write_c3d(make_c3d(exported_session().data), "session.c3d");
  return bytes;
}

TEST(C3d, HeaderWordsAreTheGuides) {
  const std::string& b = c3d_file_bytes();
  const std::size_t frames = exported_session().data.frames.size();
  ASSERT_EQ(b.size() % kC3dBlock, 0u);
  EXPECT_EQ(static_cast<std::uint8_t>(b[0]), 2);      // parameters start in block 2
  EXPECT_EQ(static_cast<std::uint8_t>(b[1]), 0x50);   // the key
  EXPECT_EQ(word(b, 2), 20);                          // 19 markers and the COM
  EXPECT_EQ(word(b, 3), 12);                          // 2 plates x 6 channels x 1 sample
  EXPECT_EQ(word(b, 4), 1);
  EXPECT_EQ(word(b, 5), static_cast<int>(frames));
  EXPECT_LT(real(b, 12), 0.0f);                       // words 7-8: negative scale, float data
  EXPECT_EQ(word(b, 10), 1);                          // analog samples per frame
  EXPECT_FLOAT_EQ(real(b, 20), 100.0f);               // words 11-12: frame rate
  // parameter section header: byte 2 the key, byte 3 its block count, byte 4 Intel (84)
  EXPECT_EQ(static_cast<std::uint8_t>(b[513]), 0x50);
  EXPECT_EQ(static_cast<std::uint8_t>(b[515]), 84);
  EXPECT_EQ(word(b, 9), 2 + static_cast<std::uint8_t>(b[514]));  // data right after it
  // the data section: 4 floats per point and 12 analog floats per frame, then zero padding
  const std::size_t data = static_cast<std::size_t>(kC3dBlock) * static_cast<std::size_t>(word(b, 9) - 1);
  EXPECT_GE(b.size(), data + frames * 4 * (4 * 20 + 12));
  EXPECT_LT(b.size(), data + frames * 4 * (4 * 20 + 12) + kC3dBlock);
}

struct Record {
  std::string name;
  int id = 0;
  int type = 0;
  std::vector<int> dims;
  std::size_t data = 0;  // byte offset of the data
};

// the parameter records walked by the guide's layout alone
std::vector<Record> walk(const std::string& b) {
  std::vector<Record> out;
  const std::size_t end = 512 + 512 * static_cast<std::size_t>(static_cast<std::uint8_t>(b[514]));
  std::size_t pos = 516;
  while (pos < end) {
    Record r;
    const int len = std::abs(static_cast<std::int8_t>(b[pos]));
    r.id = static_cast<std::int8_t>(b[pos + 1]);
    r.name = b.substr(pos + 2, static_cast<std::size_t>(len));
    const std::size_t off = pos + 2 + static_cast<std::size_t>(len);
    const int next = static_cast<std::int16_t>(word(b.substr(off, 2), 1));
    if (r.id > 0) {
      r.type = static_cast<std::int8_t>(b[off + 2]);
      const int nd = static_cast<std::uint8_t>(b[off + 3]);
      for (int d = 0; d < nd; ++d) r.dims.push_back(static_cast<std::uint8_t>(b[off + 4 + static_cast<std::size_t>(d)]));
      r.data = off + 4 + static_cast<std::size_t>(nd);
    }
    out.push_back(r);
    if (next == 0) break;
    pos = off + static_cast<std::size_t>(next);
  }
  return out;
}

TEST(C3d, ParameterRecordsFollowTheGuidesLayout) {
  const std::string& b = c3d_file_bytes();
  // the first record: the POINT group, 5 characters, id -1, offset 3 (itself and a 0 description)
  EXPECT_EQ(static_cast<std::int8_t>(b[516]), 5);
  EXPECT_EQ(static_cast<std::int8_t>(b[517]), -1);
  EXPECT_EQ(b.substr(518, 5), "POINT");
  EXPECT_EQ(word(b.substr(523, 2), 1), 3);
  const std::vector<Record> records = walk(b);
  std::map<int, std::string> groups;
  std::map<std::string, Record> params;
  for (const Record& r : records) {
    if (r.id < 0) groups[-r.id] = r.name;
  }
  for (const Record& r : records) {
    if (r.id > 0) params[groups.at(r.id) + ":" + r.name] = r;
  }
  EXPECT_EQ(groups.size(), 3u);
  for (const char* name : {"POINT:USED", "POINT:SCALE", "POINT:RATE", "POINT:DATA_START", "POINT:FRAMES",
                           "POINT:LABELS", "POINT:UNITS", "ANALOG:USED", "ANALOG:LABELS", "ANALOG:SCALE",
                           "ANALOG:OFFSET", "ANALOG:GEN_SCALE", "ANALOG:RATE", "ANALOG:UNITS",
                           "FORCE_PLATFORM:USED", "FORCE_PLATFORM:TYPE", "FORCE_PLATFORM:ZERO",
                           "FORCE_PLATFORM:CORNERS", "FORCE_PLATFORM:ORIGIN", "FORCE_PLATFORM:CHANNEL"}) {
    EXPECT_EQ(params.count(name), 1u) << name;
  }
  const Record& labels = params.at("POINT:LABELS");
  EXPECT_EQ(labels.type, -1);
  ASSERT_EQ(labels.dims.size(), 2u);
  EXPECT_EQ(labels.dims[1], 20);
  EXPECT_EQ(b.substr(labels.data, 4), "HEAD");
  const Record& corners = params.at("FORCE_PLATFORM:CORNERS");
  EXPECT_EQ(corners.type, 4);
  EXPECT_EQ(corners.dims, (std::vector<int>{3, 4, 2}));
  const Record& type = params.at("FORCE_PLATFORM:TYPE");
  EXPECT_EQ(type.type, 2);
  EXPECT_EQ(word(b.substr(type.data, 4), 1), 2);
  EXPECT_EQ(word(b.substr(type.data, 4), 2), 2);
  EXPECT_LT(real(b, params.at("POINT:SCALE").data), 0.0f);
  EXPECT_EQ(word(b.substr(params.at("POINT:DATA_START").data, 2), 1), word(b, 9));
  EXPECT_EQ(b.substr(params.at("POINT:UNITS").data, 2), "mm");
}

TEST(C3d, RoundTripThroughTheReader) {
  const C3dFile written = make_c3d(exported_session().data);
  const C3dFile read = read_c3d(c3d_file_bytes(), "session.c3d");
  EXPECT_EQ(read.point_labels, written.point_labels);
  EXPECT_EQ(read.analog_labels, written.analog_labels);
  EXPECT_EQ(read.analog_units, written.analog_units);
  EXPECT_EQ(read.point_units, "mm");
  EXPECT_DOUBLE_EQ(read.point_rate, 100.0);
  ASSERT_EQ(read.num_frames(), written.num_frames());
  for (int f = 0; f < read.num_frames(); ++f) {
    const auto uf = static_cast<std::size_t>(f);
    ASSERT_EQ(read.points[uf], written.points[uf]) << "frame " << f;
    ASSERT_EQ(read.analog[uf], written.analog[uf]) << "frame " << f;
  }
  // the points are the markers in mm, world frame
  const ExportFrame& f0 = exported_session().data.frames[10];
  EXPECT_NEAR(read.points[10][9].x(), 1000 * f0.markers[9].x(), 1e-3);
  EXPECT_NEAR(read.points[10][19].z(), 1000 * f0.pose.com.z(), 1e-3);
  ASSERT_EQ(read.plates.size(), 2u);
  for (std::size_t p = 0; p < 2; ++p) {
    EXPECT_EQ(read.plates[p].type, 2);
    EXPECT_EQ(read.plates[p].channel, written.plates[p].channel);
    EXPECT_NEAR((read.plates[p].origin - written.plates[p].origin).norm(), 0, 1e-4);
    for (int k = 0; k < 4; ++k)
      EXPECT_NEAR((read.plates[p].corners[static_cast<std::size_t>(k)] - written.plates[p].corners[static_cast<std::size_t>(k)]).norm(), 0, 1e-3);
  }
}

// The guide's type-2 plate: forces and moments about the plate origin in the plate frame; the COP
// on the surface at ORIGIN's depth: x = (-My + z0 Fx) / Fz, y = (Mx + z0 Fy) / Fz relative to the
// origin, z0 = ORIGIN z; the plate frame from the corners (x from corner 2 to 1, y from 4 to 1).
// Returns the worst distance (mm) from the boards' COP over frames with Fz >= 10 N.
double worst_type2_cop_mm(const ExportData& data, const C3dFile& c, int* checked) {
  double worst_mm = 0;
  *checked = 0;
  for (int f = 0; f < c.num_frames(); ++f) {
    for (std::size_t p = 0; p < c.plates.size(); ++p) {
      const C3dForcePlate& plate = c.plates[p];
      const std::vector<float>& a = c.analog[static_cast<std::size_t>(f)];
      auto ch = [&](int i) { return static_cast<double>(a[static_cast<std::size_t>(plate.channel[static_cast<std::size_t>(i)] - 1)]); };
      const double fx = ch(0), fy = ch(1), fz = ch(2), mx = ch(3), my = ch(4);
      if (fz < 10) continue;
      const double z0 = plate.origin.z();
      const Eigen::Vector2d local((-my + z0 * fx) / fz - plate.origin.x(), (mx + z0 * fy) / fz - plate.origin.y());
      const Eigen::Vector3d centre = 0.25 * (plate.corners[0] + plate.corners[1] + plate.corners[2] + plate.corners[3]);
      const Eigen::Vector3d x = (plate.corners[0] - plate.corners[1]).normalized();
      const Eigen::Vector3d y = (plate.corners[0] - plate.corners[3]).normalized();
      EXPECT_LT(x.cross(y).z(), -0.99) << "a plate frame with z down";
      const Eigen::Vector3d lab = centre + local.x() * x + local.y() * y;
      const ExportBoard& board = data.frames[static_cast<std::size_t>(f)].boards[p];
      worst_mm = std::max(worst_mm, (lab - 1000 * board.cop).norm());
      ++*checked;
    }
  }
  return worst_mm;
}

TEST(C3d, TypeTwoPlateCopIsTheSessionsCop) {
  int checked = 0;
  const double worst_mm = worst_type2_cop_mm(exported_session().data, read_c3d(c3d_file_bytes(), "session.c3d"), &checked);
  std::printf("type-2 COP vs the session's: worst %.2e mm over %d board frames\n", worst_mm, checked);
  EXPECT_GT(checked, 700);
  EXPECT_LT(worst_mm, 0.1);
}

// Off-centre COPs on turned boards: a sign or an axis wrong in the plate frame, the corners or the
// moments moves the COP by centimetres here (a quiet stance keeps it near the board centre).
TEST(C3d, TypeTwoPlateCopOffCentreOnTurnedBoards) {
  ExportData data = exported_session().data;
  data.board_poses[0] = BoardPose{0.3, 0.25, 0.4};
  data.board_poses[1] = BoardPose{-0.1, -0.2, -2.5};
  for (std::size_t f = 0; f < data.frames.size(); ++f) {
    for (int b = 0; b < kNumBoards; ++b) {
      const double s = static_cast<double>(f) / static_cast<double>(data.frames.size());
      const Eigen::Vector2d cop(0.18 * std::cos(7 * s + b), 0.09 * std::sin(5 * s - b));
      ExportBoard& board = data.frames[f].boards[static_cast<std::size_t>(b)];
      board.corners = corner_loads_from_cop(300 + 100 * b, cop);
      board.fz = 300 + 100 * b;
      ASSERT_TRUE(board_cop_world(data.board_poses[static_cast<std::size_t>(b)], board.corners, &board.cop));
    }
  }
  int checked = 0;
  const double worst_mm = worst_type2_cop_mm(data, read_c3d(write_c3d(make_c3d(data), "t.c3d"), "t.c3d"), &checked);
  EXPECT_EQ(checked, 2 * static_cast<int>(data.frames.size()));
  EXPECT_LT(worst_mm, 0.1);
}

TEST(C3d, ReaderRefusesWhatItCannotRead) {
  std::string b = c3d_file_bytes();
  auto expect_error = [](const std::string& bytes, const std::string& needle) {
    try {
      read_c3d(bytes, "x.c3d");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const C3dError& e) {
      EXPECT_EQ(e.file(), "x.c3d");
      EXPECT_NE(e.reason().find(needle), std::string::npos) << e.reason();
    }
  };
  std::string key = b;
  key[1] = 0x51;
  expect_error(key, "0x50");
  std::string dec = b;
  dec[515] = 85;
  expect_error(dec, "only Intel");
  std::string integer = b;
  const float one = 1.0f;
  std::memcpy(&integer[12], &one, 4);
  expect_error(integer, "integer data");
  expect_error(b.substr(0, b.size() - 4096), "the data section holds");
  expect_error(b.substr(0, 600), "shorter than");
  std::string runaway = b;
  runaway[523] = static_cast<char>(0x7f);  // the first record's offset points far past the section
  runaway[524] = 0x7f;
  EXPECT_THROW(read_c3d(runaway, "x.c3d"), C3dError);
  // a parameter section that claims one block more than lies before DATA_START: the data would
  // start inside it
  std::string overlap = b;
  overlap[514] = static_cast<char>(static_cast<unsigned char>(b[514]) + 1);
  expect_error(overlap, "is inside the parameter section");
}

// Damaged files: every byte of the header and parameter section set to random values, one at a
// time and in bursts; the reader reads the file or refuses it with a C3dError, never anything else.
TEST(C3d, DamagedFilesAreReadOrRefused) {
  const std::string& good = c3d_file_bytes();
  std::mt19937 rng(1515);
  std::uniform_int_distribution<int> byte(0, 255);
  const std::size_t data = static_cast<std::size_t>(kC3dBlock) * static_cast<std::size_t>(word(good, 9) - 1);
  std::uniform_int_distribution<std::size_t> where(0, data - 1);
  int refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string b = good;
    const int hits = trial % 2 == 0 ? 1 : 8;
    for (int h = 0; h < hits; ++h) b[where(rng)] = static_cast<char>(byte(rng));
    try {
      read_c3d(b, "damaged.c3d");
    } catch (const C3dError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 100);
}

}  // namespace
}  // namespace forcecap
