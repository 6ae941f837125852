// Star tracker and tachometer: noise statistics per sensor axis, mounting/misalignment, outage rules.
#include "sim/sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace adcs::sim;

namespace {

struct Stats {
  Vec3 s = Vec3::Zero();
  Vec3 s2 = Vec3::Zero();
  int n = 0;
  void add(const Vec3& v) {
    s += v;
    s2 += v.cwiseProduct(v);
    ++n;
  }
  Vec3 std() const {
    const Vec3 m = s / n;
    return ((s2 / n - m.cwiseProduct(m)) * (n / (n - 1.0))).cwiseSqrt();
  }
};

void check_noise(double datasheet_sigma) {
  StarTrackerParams p;
  p.datasheet_sigma = datasheet_sigma;
  p.q_SB = quat_from_rotvec(Vec3(0.3, -1.0, 0.5));  // non-trivial mount: noise is per sensor axis
  StarTracker st(p, 12345);
  const Quat q = quat_from_rotvec(Vec3(0.4, 0.1, -0.2));
  const Vec3 w(0.01, -0.02, 0.03);
  Stats att;
  Stats rate;
  const Mat3 A_SB = attitude_matrix(p.q_SB);
  for (int i = 0; i < 100000; ++i) {
    const StarTrackerSample s = st.measure(0.0, i, q, w, Vec3::UnitX());
    ASSERT_EQ(s.status, StarTrackerStatus::valid);
    const Quat q_SN_true = quat_mul(q, p.q_SB);
    const Quat q_SN_meas = quat_mul(s.q_BN, p.q_SB);
    att.add(quat_to_rotvec(quat_mul(quat_conj(q_SN_true), q_SN_meas)));
    rate.add(A_SB * (s.w_BN_B - w));
  }
  const Vec3 want_att = Vec3(0.002, 0.002, 0.02) * kDeg / datasheet_sigma;
  const Vec3 want_rate = Vec3(0.03, 0.03, 0.3) * kDeg / datasheet_sigma;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(att.std()(i) / want_att(i), 1.0, 0.03) << "attitude axis " << i;
    EXPECT_NEAR(rate.std()(i) / want_rate(i), 1.0, 0.03) << "rate axis " << i;
  }
}

}  // namespace

// REQ: sample standard deviation per axis within 3 % of the configured value over 1e5 samples.
TEST(StarTracker, NoiseStdPerSensorAxisDatasheetAs1Sigma) {
  RecordProperty("req", "SIM-SENS-01");
  check_noise(1.0);
}
TEST(StarTracker, NoiseStdPerSensorAxisDatasheetAs3Sigma) {
  RecordProperty("req", "SIM-SENS-01");
  check_noise(3.0);
}

TEST(StarTracker, NoiseOffIsExactThroughMount) {
  RecordProperty("req", "SIM-SENS-01");
  StarTrackerParams p;
  p.noise_enabled = false;
  p.q_SB = quat_from_rotvec(Vec3(0.0, kPi / 2, 0.0));
  StarTracker st(p, 1);
  const Quat q = quat_from_rotvec(Vec3(0.4, 0.1, -0.2));
  const StarTrackerSample s = st.measure(0.0, 0, q, Vec3(0.1, 0.2, 0.3), Vec3::UnitX());
  EXPECT_LT(std::min((s.q_BN - q).norm(), (s.q_BN + q).norm()), 1e-15);
  EXPECT_LT((s.w_BN_B - Vec3(0.1, 0.2, 0.3)).norm(), 1e-15);
}

TEST(StarTracker, MisalignmentBiasesTheMeasurement) {
  RecordProperty("req", "SIM-SENS-01");
  StarTrackerParams p;
  p.noise_enabled = false;
  p.misalignment_rad = Vec3(0.1 * kDeg, 0.0, 0.0);
  StarTracker st(p, 1);
  const Quat q = quat_from_rotvec(Vec3(0.4, 0.1, -0.2));
  const StarTrackerSample s = st.measure(0.0, 0, q, Vec3::Zero(), Vec3::UnitX());
  const Vec3 err = quat_to_rotvec(quat_mul(quat_conj(q), s.q_BN));
  EXPECT_NEAR(err(0), 0.1 * kDeg, 1e-15);
  EXPECT_NEAR(err(1), 0.0, 1e-15);
}

// REQ: outages exactly where the exclusion rule says ([001 4.3]: pitch and yaw both in [0.5, 3] deg).
TEST(StarTracker, ThesisExclusionBoxExactlyWhereTheRuleSays) {
  RecordProperty("req", "SIM-SENS-01");
  StarTrackerParams p;
  p.box.enabled = true;
  StarTracker st(p, 1);
  const double vals[] = {-1.0, 0.0, 0.4999, 0.5001, 1.0, 2.0, 2.9999, 3.0001, 5.0};
  int blinded = 0;
  for (double yaw : vals) {
    for (double pitch : vals) {
      for (double roll : {0.0, 10.0}) {
        // Rotation vector (x yaw, y pitch, z roll) in degrees.
        const Quat q = quat_from_rotvec(Vec3(yaw, pitch, roll) * kDeg);
        const Vec3 phi = quat_to_rotvec(q) / kDeg;
        const bool expect = phi(0) >= 0.5 && phi(0) <= 3.0 && phi(1) >= 0.5 && phi(1) <= 3.0;
        const bool in_box = yaw > 0.5 && yaw < 3.0 && pitch > 0.5 && pitch < 3.0;
        EXPECT_EQ(expect, in_box) << yaw << " " << pitch;
        EXPECT_EQ(st.blinded(0.0, q, Vec3::UnitX()), in_box) << yaw << " " << pitch << " " << roll;
        const StarTrackerSample s = st.measure(0.0, 0, q, Vec3::Zero(), Vec3::UnitX());
        EXPECT_EQ(s.status == StarTrackerStatus::sun_blind, in_box);
        blinded += in_box ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(blinded, 4 * 4 * 2);
}

TEST(StarTracker, SunConeAndScriptedWindows) {
  RecordProperty("req", "SIM-SENS-01");
  StarTrackerParams p;
  p.sun_exclusion_half_angle_rad = 30.0 * kDeg;
  p.outages.push_back(TimeWindow{10.0, 20.0});
  StarTracker st(p, 1);
  const Quat q = quat_identity();  // boresight +z_S = +z_N
  auto sun = [](double ang_deg) { return Vec3(std::sin(ang_deg * kDeg), 0.0, std::cos(ang_deg * kDeg)); };
  EXPECT_TRUE(st.blinded(0.0, q, sun(29.9)));
  EXPECT_FALSE(st.blinded(0.0, q, sun(30.1)));
  EXPECT_FALSE(st.blinded(0.0, q, sun(150.0)));
  EXPECT_FALSE(st.blinded(9.999, q, sun(90.0)));
  EXPECT_TRUE(st.blinded(10.0, q, sun(90.0)));
  EXPECT_TRUE(st.blinded(19.999, q, sun(90.0)));
  EXPECT_FALSE(st.blinded(20.0, q, sun(90.0)));
}

TEST(Tachometer, QuantizationAndNoise) {
  RecordProperty("req", "SIM-SENS-01");
  TachometerParams p;
  p.quantum_rad_s = 0.01;
  Tachometer t(p, 3);
  EXPECT_DOUBLE_EQ(t.measure(0.123456), 0.12);
  EXPECT_DOUBLE_EQ(t.measure(-0.126), -0.13);
  TachometerParams pn;
  pn.noise_rad_s = 0.5;
  Tachometer tn(pn, 4);
  double s = 0.0;
  double s2 = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double e = tn.measure(100.0) - 100.0;
    s += e;
    s2 += e * e;
  }
  EXPECT_NEAR(std::sqrt(s2 / n - (s / n) * (s / n)) / 0.5, 1.0, 0.03);
}

TEST(Gyro, ScaleFactorAndConstantBiasExactWithoutNoise) {
  RecordProperty("req", "SIM-SENS-01");
  GyroParams p;
  p.enabled = true;
  p.noise_enabled = false;
  p.arw_rad_rt_s = 1e-3;
  p.bias0_rad_s = Vec3(1e-4, -2e-4, 3e-4);
  p.scale_factor = Vec3(1e-3, 0.0, -1e-3);
  Gyro g(p, 7);
  const Vec3 w(0.1, -0.2, 0.3);
  const Vec3 m = g.measure(w, 0.01);
  EXPECT_DOUBLE_EQ(m(0), 0.1 * 1.001 + 1e-4);
  EXPECT_DOUBLE_EQ(m(1), -0.2 - 2e-4);
  EXPECT_DOUBLE_EQ(m(2), 0.3 * 0.999 + 3e-4);
}

TEST(Gyro, AngleRandomWalkAndBiasRandomWalkStatistics) {
  RecordProperty("req", "SIM-SENS-01");
  GyroParams p;
  p.enabled = true;
  p.arw_rad_rt_s = 0.15 * kDeg / 60.0;  // 0.15 deg/sqrt(h)
  const double T = 0.01;
  Gyro g(p, 11);
  double s2 = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double e = g.measure(Vec3::Zero(), T)(0);
    s2 += e * e;
  }
  EXPECT_NEAR(std::sqrt(s2 / n) / (p.arw_rad_rt_s / std::sqrt(T)), 1.0, 0.02);
  // bias random walk: after N steps the bias spread is rrw sqrt(N T) (over many independent gyros)
  GyroParams pr;
  pr.enabled = true;
  pr.rrw_rad_s_rt_s = 1e-6;
  double b2 = 0.0;
  const int m = 400;
  for (int k = 0; k < m; ++k) {
    Gyro gr(pr, 1000 + static_cast<std::uint64_t>(k));
    for (int i = 0; i < 100; ++i) (void)gr.measure(Vec3::Zero(), T);
    b2 += gr.bias()(1) * gr.bias()(1);
  }
  EXPECT_NEAR(std::sqrt(b2 / m) / (1e-6 * std::sqrt(100 * T)), 1.0, 0.1);
}

TEST(Gyro, SameSeedSameStream) {
  RecordProperty("req", "SIM-SENS-01");
  GyroParams p;
  p.enabled = true;
  p.arw_rad_rt_s = 1e-4;
  p.bias_instability_rad_s = 1e-5;
  Gyro a(p, 5), b(p, 5), c(p, 6);
  for (int i = 0; i < 10; ++i) {
    const Vec3 x = a.measure(Vec3(0.01, 0.0, 0.0), 0.01);
    EXPECT_EQ(x, b.measure(Vec3(0.01, 0.0, 0.0), 0.01));
    EXPECT_NE(x, c.measure(Vec3(0.01, 0.0, 0.0), 0.01));
  }
}
