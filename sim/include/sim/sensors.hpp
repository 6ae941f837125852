// Sensor models: star tracker (Sinclair S3S, [001 3.1.1, Table 3.1]) and wheel tachometer.
#pragma once

#include "sim/math.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace adcs::sim {

struct TimeWindow {
  double start_s = 0.0;  //!< [s] inclusive
  double end_s = 0.0;    //!< [s] exclusive
  bool contains(double t) const { return t >= start_s && t < end_s; }
};

/// Thesis exclusion rule of [001 4.3]: the Sun is placed where the attitude rotation-vector components
/// about the listed body axes (0 = x yaw, 1 = y pitch, 2 = z roll) all lie in [lo_deg, hi_deg]
/// (|component| when use_abs).
struct ExclusionBox {
  bool enabled = false;
  std::array<bool, 3> axes{{true, true, false}};
  double lo_deg = 0.5;
  double hi_deg = 3.0;
  bool use_abs = false;
};

enum class StarTrackerStatus : std::int8_t { valid = 0, sun_blind = 1, no_solution = 2 };

struct StarTrackerParams {
  bool enabled = true;
  double rate_hz = 2.0;                 //!< [Hz] sample rate (its period: an integer number of FSW periods)
  double latency_s = 0.0;               //!< [s] exposure-to-delivery delay (integer number of FSW periods)
  bool noise_enabled = true;
  Vec3 attitude_noise_rad = Vec3(0.002, 0.002, 0.02) * kDeg;  //!< datasheet accuracy, sensor axes
  Vec3 rate_noise_rad_s = Vec3(0.03, 0.03, 0.3) * kDeg;       //!< datasheet accuracy, sensor axes
  double datasheet_sigma = 1.0;         //!< datasheet value = datasheet_sigma * standard deviation
  Quat q_SB = quat_identity();          //!< nominal mounting (B -> S), known to the FSW
  Vec3 misalignment_rad = Vec3::Zero(); //!< true extra rotation of S after the nominal mount (S axes)
  double sun_exclusion_half_angle_rad = 0.0;  //!< cone about the boresight +z_S (0: no cone)
  ExclusionBox box;
  std::vector<TimeWindow> outages;      //!< scripted outages (fault injection)
};

struct StarTrackerSample {
  double sample_time_s = 0.0;   //!< [s] exposure time of the measurement
  std::int64_t sample_step = 0; //!< [-] FSW step at which it was taken
  Quat q_BN = quat_identity();  //!< measured attitude (through the nominal mounting)
  Vec3 w_BN_B = Vec3::Zero();   //!< [rad/s] measured rate (through the nominal mounting)
  StarTrackerStatus status = StarTrackerStatus::no_solution;
};

class StarTracker {
 public:
  StarTracker(const StarTrackerParams& p, std::uint64_t seed);
  const StarTrackerParams& params() const { return p_; }

  /// Standard deviations actually sampled (datasheet / datasheet_sigma, or 0 when noise is off).
  Vec3 attitude_sigma() const;
  Vec3 rate_sigma() const;

  /// True mounting q_SB (nominal then misalignment).
  Quat q_SB_true() const { return q_SB_true_; }

  /// Outage rule: scripted window, Sun within the cone about the boresight, or thesis box rule.
  bool blinded(double t, const Quat& q_BN, const Vec3& sun_N) const;

  /// Take a measurement of the true state (always draws 6 normal deviates so the stream is fixed).
  StarTrackerSample measure(double t_exposure, std::int64_t step, const Quat& q_BN, const Vec3& w_BN_B,
                            const Vec3& sun_N);

 private:
  StarTrackerParams p_;
  Quat q_SB_true_;
  Rng rng_;
};

struct TachometerParams {
  bool enabled = true;
  double noise_rad_s = 0.0;    //!< [rad/s] 1-sigma white noise
  double quantum_rad_s = 0.0;  //!< [rad/s] quantization step (0: none), rounding to nearest
};

class Tachometer {
 public:
  Tachometer(const TachometerParams& p, std::uint64_t seed);
  const TachometerParams& params() const { return p_; }
  /// Measured relative rotor speed [rad/s].
  double measure(double true_speed_rad_s);

 private:
  TachometerParams p_;
  Rng rng_;
};

/// Rate gyro (docs/sim.md, docs/mekf.md): w_meas = (I + diag(sf)) w + b0 + b_rw + b_gm + n_arw, sampled once per FSW
/// step. n_arw: white, sigma = arw / sqrt(T) (angle random walk arw over the period T); b_rw: bias random
/// walk, increment sigma = rrw sqrt(T); b_gm: bias instability as a first-order Gauss-Markov process with
/// stationary sigma bias_instability and correlation time tau (starts at 0); b0 a constant bias. Always
/// draws 9 normal deviates per sample (fixed stream).
struct GyroParams {
  bool enabled = false;
  bool noise_enabled = true;
  double arw_rad_rt_s = 0.0;              //!< [rad/s^0.5] angle random walk
  double bias_instability_rad_s = 0.0;    //!< [rad/s] Gauss-Markov stationary sigma
  double bias_instability_tau_s = 300.0;  //!< [s] its correlation time
  double rrw_rad_s_rt_s = 0.0;            //!< [rad/s^1.5] bias (rate) random walk
  Vec3 bias0_rad_s = Vec3::Zero();        //!< [rad/s] constant bias
  Vec3 scale_factor = Vec3::Zero();       //!< [-] scale-factor error per axis (ppm * 1e-6)
};

class Gyro {
 public:
  Gyro(const GyroParams& p, std::uint64_t seed);
  const GyroParams& params() const { return p_; }
  /// Measure the true body rate; period_s is the sample period T.
  Vec3 measure(const Vec3& w_BN_B, double period_s);
  /// Current total bias b0 + b_rw + b_gm [rad/s] (after the last sample).
  Vec3 bias() const { return p_.bias0_rad_s + b_rw_ + b_gm_; }

 private:
  GyroParams p_;
  Rng rng_;
  Vec3 b_rw_ = Vec3::Zero();
  Vec3 b_gm_ = Vec3::Zero();
};

}  // namespace adcs::sim
