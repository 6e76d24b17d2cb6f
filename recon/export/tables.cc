// The text-table exports (recon/export/tables.h).
#include "recon/export/tables.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "recon/export/bvh_export.h"

namespace forcecap {

namespace {

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void add_vec(std::ostringstream& s, const Eigen::Vector3d& v, char sep) {
  s << sep << num(v.x()) << sep << num(v.y()) << sep << num(v.z());
}

constexpr int kLeft = static_cast<int>(BoardSide::kLeft);
constexpr int kRight = static_cast<int>(BoardSide::kRight);

}  // namespace

std::string motion_csv_header() {
  return "t,com_x,com_y,com_z,p_x,p_y,p_z,l_x,l_y,l_z,"
         "lfoot_fz,lfoot_cop_x,lfoot_cop_y,lfoot_cop_z,rfoot_fz,rfoot_cop_x,rfoot_cop_y,rfoot_cop_z,"
         "lcontact,rcontact,flags";
}

std::string format_motion_csv(const ExportData& data) {
  require_boards(data, "the motion CSV");
  std::ostringstream s;
  s << motion_csv_header() << "\n";
  const Eigen::Vector3d none = Eigen::Vector3d::Constant(std::nan(""));
  for (const ExportFrame& f : data.frames) {
    s << num(f.pose.t);
    add_vec(s, f.pose.com, ',');
    add_vec(s, f.pose.p, ',');
    add_vec(s, f.pose.l, ',');
    for (const int b : {kLeft, kRight}) {
      const ExportBoard& board = f.boards[static_cast<std::size_t>(b)];
      s << ',' << num(board.fz);
      add_vec(s, board.cop_valid ? board.cop : none, ',');
    }
    s << ',' << (f.pose.lcontact ? 1 : 0) << ',' << (f.pose.rcontact ? 1 : 0) << ',' << f.pose.flags << "\n";
  }
  return s.str();
}

std::string format_mot(const ExportData& data, const std::string& name) {
  require_boards(data, "the OpenSim .mot");
  const char* sides[] = {"", "1_"};  // right foot, then left (OpenSim's example GRF files)
  std::vector<std::string> columns = {"time"};
  for (const char* p : sides)
    for (const char* c : {"vx", "vy", "vz", "px", "py", "pz"}) columns.push_back(std::string(p) + "ground_force_" + c);
  for (const char* p : sides)
    for (const char* c : {"x", "y", "z"}) columns.push_back(std::string(p) + "ground_torque_" + c);
  std::ostringstream s;
  s << name << "\nversion=1\nnRows=" << data.frames.size() << "\nnColumns=" << columns.size()
    << "\ninDegrees=no\nendheader\n";
  for (std::size_t i = 0; i < columns.size(); ++i) s << (i ? "\t" : "") << columns[i];
  s << "\n";
  const Eigen::Matrix3d c = yup_from_world();
  for (const ExportFrame& f : data.frames) {
    s << num(f.pose.t);
    for (const int b : {kRight, kLeft}) {
      const ExportBoard& board = f.boards[static_cast<std::size_t>(b)];
      add_vec(s, c * Eigen::Vector3d(0, 0, board.fz), '\t');
      add_vec(s, c * board.cop, '\t');
    }
    for (int k = 0; k < 6; ++k) s << "\t0";
    s << "\n";
  }
  return s.str();
}

std::string format_trc(const ExportData& data, const std::string& name) {
  require_even_clock(data, "TRC");
  const double rate = 1.0 / data.frame_time;
  const std::size_t n = data.frames.size();
  std::ostringstream s;
  s << "PathFileType\t4\t(X/Y/Z)\t" << name << "\n"
    << "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
    << num(rate) << "\t" << num(rate) << "\t" << n << "\t" << kNumExportMarkers << "\tmm\t" << num(rate)
    << "\t1\t" << n << "\n";
  s << "Frame#\tTime";
  for (const std::string& m : export_marker_names()) s << "\t" << m << "\t\t";
  s << "\n\t";
  for (int m = 1; m <= kNumExportMarkers; ++m) s << "\tX" << m << "\tY" << m << "\tZ" << m;
  s << "\n\n";
  const Eigen::Matrix3d c = yup_from_world();
  for (std::size_t i = 0; i < n; ++i) {
    s << i + 1 << "\t" << num(data.frames[i].pose.t);
    for (const Eigen::Vector3d& p : data.frames[i].markers) add_vec(s, 1000.0 * (c * p), '\t');
    s << "\n";
  }
  return s.str();
}

}  // namespace forcecap
