// The sensor-sample and pose types: the contract between the sources (sim/, hw/, recorded
// sessions) and the reconstruction. SI units, world frame z up, x forward (the subject's anterior),
// y to the subject's left. Every sample carries its own device timestamp in seconds.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace forcecap {

// Board index: the left board is at y > 0.
enum class BoardSide : int { kLeft = 0, kRight = 1 };
inline constexpr int kNumBoards = 2;

// Corner order is the Linux kernel's, in the board's own frame: top-right, bottom-right,
// top-left, bottom-left. The board frame has x to the board's right (TR, BR at x > 0) and y to
// its top (TR, TL at y > 0), origin at the centre of the sensor rectangle, z up.
enum Corner : int { kTR = 0, kBR = 1, kTL = 2, kBL = 3 };
inline constexpr int kNumCorners = 4;

// Sensor rectangle of a Wii Balance Board (docs/sensors.md): 433 mm left-right, 238 mm top-bottom.
inline constexpr double kBoardSensorSpanX = 0.433;
inline constexpr double kBoardSensorSpanY = 0.238;
// Outer plate size (board frame x, y) and the height of its top surface above the floor.
inline constexpr double kBoardPlateSizeX = 0.511;
inline constexpr double kBoardPlateSizeY = 0.316;
inline constexpr double kBoardSurfaceHeight = 0.053;

// One report of one board: the four vertical corner loads in newtons.
struct BoardSample {
  double t = 0;                       // device timestamp, s
  int board = 0;                      // BoardSide as int
  std::array<double, kNumCorners> load{};  // N, order TR BR TL BL
};

// PlayStation Move style positions of both hand spheres in the world frame.
struct HandSample {
  double t = 0;
  Eigen::Vector3d left = Eigen::Vector3d::Zero();   // m
  Eigen::Vector3d right = Eigen::Vector3d::Zero();  // m
  bool left_valid = true;
  bool right_valid = true;
};

// Wiimote accelerometer and gyro of one hand, in the device frame. The accelerometer measures
// specific force (it reads +9.81 m/s^2 upward at rest).
struct ImuSample {
  double t = 0;
  int hand = 0;                                        // 0 left, 1 right
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();     // m/s^2
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();      // rad/s
};

// The 15 OpenNI/NiTE skeleton joints, in this order.
enum class SkeletonJoint : int {
  kHead, kNeck, kTorso, kLShoulder, kRShoulder, kLElbow, kRElbow, kLHand, kRHand,
  kLHip, kRHip, kLKnee, kRKnee, kLFoot, kRFoot
};
inline constexpr int kNumSkeletonJoints = 15;
// snake_case names used for columns: head, neck, torso, lshoulder, ...
const std::array<const char*, kNumSkeletonJoints>& skeleton_joint_names();

struct SkeletonSample {
  double t = 0;
  std::array<Eigen::Vector3d, kNumSkeletonJoints> pos{};  // m, world frame
  std::array<double, kNumSkeletonJoints> confidence{};    // 0..1
};

// Ground truth from the simulator (or an external mocap). qpos follows the humanoid's joint order
// (Session::meta.qpos_names); l is the angular momentum about the COM.
struct TruthRecord {
  double t = 0;
  Eigen::VectorXd qpos;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();     // linear momentum, kg m/s
  Eigen::Vector3d l = Eigen::Vector3d::Zero();     // angular momentum about the COM, kg m^2/s
  Eigen::Vector3d lhand = Eigen::Vector3d::Zero();
  Eigen::Vector3d rhand = Eigen::Vector3d::Zero();
  Eigen::Vector3d lfoot = Eigen::Vector3d::Zero();
  Eigen::Vector3d rfoot = Eigen::Vector3d::Zero();
  Eigen::Vector3d lgrf = Eigen::Vector3d::Zero();  // full contact force on the left board, N
  Eigen::Vector3d rgrf = Eigen::Vector3d::Zero();
  bool lcontact = false;
  bool rcontact = false;
};

// Flags on a reconstructed pose frame: one bit per cause (docs/session_format.md, poses.csv).
enum PoseFlag : std::uint32_t {
  kPoseOk = 0,
  // A board of the set-up reported nothing for longer than ResampleParams::stale_s (0.25 s): its
  // last load is held. In one-board mode (Calibration::single_board) the unused board is not part
  // of the set-up and never sets its bit.
  kPoseNoLeftBoard = 1u << 0,
  kPoseNoRightBoard = 1u << 1,
  kPoseNoHands = 1u << 2,       // the method's hand source tracks neither hand
  // A sample was dropped in this frame: a NaN or infinite value, a corner load outside the
  // board's range or a board total above three body weights (ResampleParams), a hand, skeleton or
  // IMU value outside the physical ranges below, or a board report older than the previous one.
  kPoseBadSample = 1u << 3,
  kPoseNotCalibrated = 1u << 4,  // no calibration: the T-pose is output
  kPoseOffBoards = 1u << 5,     // part of the weight rests off the boards: vertical COM held
  // A board of the set-up has been silent for longer than ComVerticalParams::long_gap_s (0.5 s):
  // the vertical COM is held until the board reports again.
  kPoseBoardGap = 1u << 6,
};

// Physical ranges of the tracker streams; a sample outside them is dropped and flagged
// kPoseBadSample. Positions (hand spheres, skeleton joints): every coordinate within 10 m of the
// world origin, the largest room a tracker covers. Wiimote accelerometer: every axis within 8 g,
// beyond the device's 10-bit range (+-512 counts at about 100 counts per g, +-5.1 g). Gyro: every
// axis within 2500 deg/s, beyond the MotionPlus fast-mode full scale of 2000 deg/s. Skeleton
// confidence in 0..1.
inline constexpr double kMaxTrackerPositionM = 10.0;
inline constexpr double kMaxImuAccelMps2 = 8 * 9.81;
inline constexpr double kMaxImuGyroRadps = 2500 * 3.14159265358979323846 / 180;

// One reconstructed frame: the output of the pipeline.
struct PoseRecord {
  double t = 0;
  Eigen::VectorXd qpos;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d l = Eigen::Vector3d::Zero();
  Eigen::Vector3d lfoot = Eigen::Vector3d::Zero();
  Eigen::Vector3d rfoot = Eigen::Vector3d::Zero();
  bool lcontact = false;
  bool rcontact = false;
  std::uint32_t flags = kPoseOk;
};

}  // namespace forcecap
