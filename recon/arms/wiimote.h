// The Wiimote source of the arm stage (paper section 5): per arm, the gyro-gravity baseline
// (gyro-integrated orientation with an accelerometer tilt correction, then a small pointing IK on
// the forearm direction) gives the 4 arm joint angles (shoulder x, y, z, elbow), and a trained
// cascade-correlation net, X = [baseline angles, accel, gyro], corrects them (WiimoteArmNets in
// recon/arms/arm_model.h). The angles give hand targets by forward kinematics on the current body
// pose. Also here: the nets' training data, training and files. Details: docs/arms.md.
#pragma once

#include <array>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "recon/arms/arm_model.h"
#include "recon/body/kinematics.h"
#include "recon/contract/samples.h"
#include "recon/learn/cascor.h"

namespace forcecap {

// The Wiimote source's state and workspace, sized for one ArmModel at construction.
struct WiimoteState {
  explicit WiimoteState(const ArmModel& model);

  std::array<ArmAngles, 2> angles{};             // the source's output
  std::array<ArmAngles, 2> base{};               // baseline angles (its own closed loop)
  std::array<Eigen::Matrix3d, 2> orientation{};  // baseline: IMU frame to world
  std::array<Eigen::Vector3d, 2> accel{};        // frame averages (held when missing)
  std::array<Eigen::Vector3d, 2> gyro{};
  std::array<bool, 2> have_imu{};
  // workspace
  BodyData data;
  Eigen::VectorXd work;
  Jacobian3 jacp;
  Jacobian3 jacr;
  std::vector<double> scratch;
};

// Starts from a pose (size nq, checked by the caller): the arm angles and the baseline's hand
// orientations are the pose's, the IMU averages are cleared.
void wiimote_reset(const ArmModel& model, WiimoteState& state, const Eigen::VectorXd& qpos);

// Averages the frame's IMU samples per hand (imu_count entries, both hands mixed), runs the
// baseline and, with WiimoteMethod::kNet, the net's correction, and writes arm_angles,
// arm_angle_weight, wiimote_hand and pointing into out (kArmLeftImuMissing / kArmRightImuMissing
// for a hand without samples, whose last averages are held). body_pose (size nq) carries the
// trunk. With WiimoteMethod::kNone only the weights are written (0). Allocates nothing.
void wiimote_step(const ArmModel& model, WiimoteState& state, const ImuSample* imu, int imu_count,
                  const Eigen::VectorXd& body_pose, ArmTargets& out);

// One training recording of one arm on a fixed frame clock: true arm angles at frames
// t_k = t0 + k dt, the raw IMU samples of that hand and, optionally, the true body pose (size nq of
// the reference body make_humanoid(Subject{})) of every frame, whose trunk carries the baseline's
// arm; without poses the trunk is the canonical one (root at the origin, every other joint 0).
struct ArmSequence {
  int hand = 0;
  double t0 = 0;
  double dt = 0.01;
  std::vector<ArmAngles> q;
  std::vector<ImuSample> imu;
  std::vector<Eigen::VectorXd> pose;  // empty, or one per frame
};

// Frame averages of a sequence's IMU samples of its hand: frame k averages the samples with
// t in (t_k - dt, t_k]; a frame without samples holds the previous average (zero before the first).
void average_imu_per_frame(const ArmSequence& seq, std::vector<Eigen::Vector3d>* accel,
                           std::vector<Eigen::Vector3d>* gyro);

// The gyro-gravity baseline's angles of every frame of a sequence, run as the streaming stage runs
// it (ArmTracker with WiimoteMethod::kGyroGravity on the reference body, reset to the first true
// angles, fed the samples with t <= t_k at frame k). Throws std::invalid_argument on a bad sequence.
std::vector<ArmAngles> baseline_arm_angles(const ArmSequence& seq);

// Appends the rows of one sequence, given its baseline angles (n entries): rows k = 0 .. n - 1 with
// X = [baseline(k), accel(k), gyro(k)] (the frame averages of average_imu_per_frame, the samples
// the stage has at frame k) and target q(k) - baseline(k): the paper's map to the arm angles, as a
// correction of the baseline of the same frame. Throws std::invalid_argument on a bad sequence.
void append_arm_rows(const ArmSequence& seq, const std::vector<ArmAngles>& baseline,
                     std::vector<double>* inputs, std::vector<double>* targets);

// Training matrices of every sequence of one hand: rows x kArmNetInputs and rows x kArmJoints.
// Throws std::invalid_argument on a bad sequence or no rows.
void build_arm_training(const std::vector<ArmSequence>& sequences, int hand,
                        Eigen::MatrixXd* inputs, Eigen::MatrixXd* targets);

// Training schedule of the Wiimote nets.
struct ArmTrainOptions {
  CascorOptions cascor;
  // train_wiimote_arm_nets: every validation_every-th session (per hand, 1-based position
  // validation_every, 2 validation_every, ...) is held out to choose the gain; a hand with fewer
  // sessions than validation_every holds out its last one
  int validation_every = 4;
  // gains tried on the held-out sessions; the one with the smallest mean hand error is kept
  std::vector<double> gains = {0.0, 0.25, 0.5, 0.75, 1.0};
  double max_correction_rad = 0.3;
};

// Trains the correction net of one hand on every sequence of that hand. Throws
// std::invalid_argument on bad sequences or options.
CascorNet train_arm_net(const std::vector<ArmSequence>& sequences, int hand,
                        const ArmTrainOptions& options, CascorReport* report = nullptr);

// Mean distance (m) of the hand (Move site) of the corrected angles, base + clamp(gain net), from
// the true hand, over every frame of the sequences, on the reference body with each sequence's
// trunk. gain 0 is the baseline's error. Throws std::invalid_argument on bad sequences.
double arm_hand_error(const WiimoteArmNets& nets, double gain,
                      const std::vector<ArmSequence>& sequences);

// What train_wiimote_arm_nets measured on its held-out sessions: the mean hand error (m) of each
// tried gain, in ArmTrainOptions::gains order, and the kept gain.
struct ArmTrainReport {
  std::vector<double> validation_hand_error_m;
  double gain = 0;
  std::size_t train_sequences = 0;
  std::size_t validation_sequences = 0;
};

// Trains both nets on the sequences outside the validation share and chooses the gain on the
// validation share (a gain of 0, the baseline, wins when the nets do not help there). Throws
// std::invalid_argument on bad sequences or options, or when a hand has fewer than 2 sequences.
WiimoteArmNets train_wiimote_arm_nets(const std::vector<ArmSequence>& sequences, double frame_dt,
                                      const ArmTrainOptions& options,
                                      ArmTrainReport* report = nullptr);

// Writes both nets as one JSON file: {"format": "forcecap.wiimote_arm_nets", "version": 3,
// "frame_dt": s, "gain": g, "max_correction_rad": rad, "left": <network>, "right": <network>}
// (networks as in recon/learn/cascor.h).
void save_wiimote_arm_nets(const WiimoteArmNets& nets, const std::filesystem::path& file);
// Reads such a file; throws ModelFileError naming the file on I/O failure, malformed content, a
// bad checksum, nets of the wrong size, a negative gain or bound, or versions 1 and 2 (nets of
// other formulations).
WiimoteArmNets load_wiimote_arm_nets(const std::filesystem::path& file);

}  // namespace forcecap
