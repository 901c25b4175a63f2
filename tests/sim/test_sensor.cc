// F/T sensor: noise standard deviation before and after the DSP, bias, the DSP's frequency
// response against the 2nd-order Butterworth it implements, the asynchronous 7.8 kHz -> 1 kHz
// read-out, and the sign convention (force ON the probe).
#include <cmath>
#include <cstdio>
#include <vector>

#include "helpers.h"
#include "plant.h"
#include "runner.h"

using namespace simtest;

namespace {
constexpr double kPi = 3.14159265358979323846;
std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}
// amplitude and phase of y at frequency f (least-squares sine fit)
void sine_fit(const std::vector<double>& y, double f, double fs, double* amp, double* ph) {
  double sc = 0, ss = 0;
  const double len = static_cast<double>(y.size());
  for (size_t n = 0; n < y.size(); ++n) {
    double t = static_cast<double>(n);
    sc += y[n] * std::cos(2 * kPi * f * t / fs);
    ss += y[n] * std::sin(2 * kPi * f * t / fs);
  }
  sc *= 2.0 / len;
  ss *= 2.0 / len;
  *amp = std::hypot(sc, ss);
  *ph = std::atan2(sc, ss);  // y = A sin(ωt + ph)
}
}  // namespace

// Raw ADC noise = ft.noise_std (plus the quantization's lsb²/12); after the low-pass the noise
// falls as the Butterworth's noise bandwidth says: σ_out = σ·sqrt(2·ENBW/fs), ENBW = 1.1107·fc
// for a 2nd-order Butterworth.
TEST(sensor_noise_std_raw_and_filtered) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.ft_bias[0] = cfg.ft_bias[1] = 0;
  for (double sigma : {0.03, 0.2}) {
    cfg.ft_noise_std = sigma;
    scara::FtDsp dsp(cfg, 11);
    const int n = 200000;
    double s1 = 0, s2 = 0, o1 = 0, o2 = 0;
    double f[2] = {0, 0};
    for (int k = 0; k < 1000; ++k) dsp.adc_sample(f);
    for (int k = 0; k < n; ++k) {
      dsp.adc_sample(f);
      double r = dsp.last_raw(0) * dsp.lsb(), o = dsp.out(1) * dsp.lsb();
      s1 += r;
      s2 += r * r;
      o1 += o;
      o2 += o * o;
    }
    double raw_std = std::sqrt(s2 / n - (s1 / n) * (s1 / n));
    double out_std = std::sqrt(o2 / n - (o1 / n) * (o1 / n));
    double lsb = dsp.lsb();
    double raw_expect = std::sqrt(sigma * sigma + lsb * lsb / 12);
    double out_expect = sigma * std::sqrt(2 * 1.1107 * cfg.dsp_cutoff_hz / cfg.dsp_rate_hz);
    note(fmt("noise_std %.3f N: raw %.4f N (expect %.4f), DSP out %.4f N", sigma, raw_std, raw_expect, out_std) +
         fmt(" (expect %.4f)", out_expect));
    CHECK_NEAR(raw_std, raw_expect, 0.02 * raw_expect);
    CHECK_NEAR(out_std, out_expect, 0.05 * out_expect);
    CHECK_NEAR(s1 / n, 0.0, 0.01 * sigma + lsb);
  }
}

// Gain and phase of the DSP stage at 10 Hz .. 3 kHz against |H| of the analog 2nd-order
// Butterworth it is designed from (bilinear transform, pre-warped at fc): equal within 0.2 dB
// up to 2·fc; -3 dB and -90° at fc; strong attenuation towards the 1 kHz read-out's Nyquist.
TEST(dsp_frequency_response) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.ft_noise_std = 0;
  cfg.ft_bias[0] = cfg.ft_bias[1] = 0;
  const double fs = cfg.dsp_rate_hz, fc = cfg.dsp_cutoff_hz;
  for (double f : {10.0, 50.0, 100.0, 200.0, 400.0, 1000.0, 2000.0, 3000.0}) {
    scara::FtDsp dsp(cfg, 1);
    const int settle = 4000, n = 39000;  // n = whole periods for every f listed
    std::vector<double> y;
    for (int k = 0; k < settle + n; ++k) {
      double x[2] = {30.0 * std::sin(2 * kPi * f * k / fs), 0};
      dsp.adc_sample(x);
      if (k >= settle) y.push_back(dsp.out(0) * dsp.lsb());
    }
    double amp, ph;
    sine_fit(y, f, fs, &amp, &ph);
    // phase of y relative to the input: the fit started at k = settle
    double ph_in = std::fmod(2 * kPi * f * settle / fs, 2 * kPi);
    double dph = std::remainder(ph - ph_in, 2 * kPi);
    double gain_db = 20 * std::log10(amp / 30.0);
    double analog_db = -10 * std::log10(1 + std::pow(f / fc, 4));
    // digital (bilinear) response, from the pre-warped frequency
    double fw = std::tan(kPi * f / fs) / std::tan(kPi * fc / fs);
    double digital_db = -10 * std::log10(1 + std::pow(fw, 4));
    note(fmt("%6.0f Hz: gain %7.2f dB (analog Butterworth %7.2f, bilinear %7.2f)", f, gain_db, analog_db, digital_db) +
         fmt(", phase %.1f deg", dph * 180 / kPi));
    CHECK_NEAR(gain_db, digital_db, 0.05 + 0.002 * std::fabs(digital_db));
    if (f <= 2 * fc) CHECK_NEAR(gain_db, analog_db, 0.2);
    if (f == fc) {
      CHECK_NEAR(gain_db, -3.01, 0.05);
      CHECK_NEAR(dph * 180 / kPi, -90.0, 1.0);
    }
    if (f >= 1000) CHECK(gain_db < -25);
  }
}

// In the plant: with no contact the 1 kHz read-out averages the bias (0.8 N, -0.5 N); the DSP
// output index advances 7.8 samples per ms on average (7 or 8, asynchronous to the SYNC), and
// 3.9 with decimation 2.
TEST(sensor_bias_and_async_readout) {
  for (int dec : {1, 2}) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    cfg.dsp_decimation = dec;
    scara::Plant p(cfg, nullptr);
    double q0[2] = {0.2, 1.0};
    p.reset(4, q0);
    uint32_t i0 = p.sample().dsp_index, prev = i0;
    int dmin = 1 << 30, dmax = 0;
    double fx = 0, fy = 0;
    const int n = 2000;
    scara::DriveCommand off[2] = {{0, false}, {0, false}};
    for (int k = 0; k < n; ++k) {
      p.step_1ms(off);
      int di = static_cast<int>(p.sample().dsp_index - prev);
      prev = p.sample().dsp_index;
      dmin = std::min(dmin, di);
      dmax = std::max(dmax, di);
      fx += counts_to_n(cfg, p.sample().force[0]);
      fy += counts_to_n(cfg, p.sample().force[1]);
    }
    double rate = (p.sample().dsp_index - i0) / (n * 1e-3);
    note(fmt("decimation %.0f: DSP outputs per ms %.0f..%.0f, mean rate %.1f Hz", dec, dmin, dmax, rate) +
         fmt("; mean force (%.4f, %.4f) N", fx / n, fy / n));
    CHECK_NEAR(rate, cfg.dsp_rate_hz / dec, 1.0);
    CHECK(dmax - dmin == 1);
    CHECK_NEAR(fx / n, cfg.ft_bias[0], 0.002);
    CHECK_NEAR(fy / n, cfg.ft_bias[1], 0.002);
  }
}

// Sign convention: the probe pushed in +x against a wall reads fx < 0 (force ON the probe),
// and with the sensor yawed by +90° the same force appears on the sensor's +y axis.
TEST(sensor_sign_convention) {
  for (double yaw : {0.0, 90.0}) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    cfg.ft_yaw_deg = yaw;
    cfg.ft_bias[0] = cfg.ft_bias[1] = 0;
    double q0[2] = {-0.6, 1.4};
    scara::ArmGeometry geo = scara::load_arm_geometry(cfg.model_file);
    scara::Vec2 tip = scara::fk(geo, q0);
    // wall face at x = tip.x + ball radius + 0.5 mm, normal -x
    scara::Workpiece wall = scara::Workpiece::polygon(
        "wall", scara::Material::Iron, {{0, -0.04}, {0.02, -0.04}, {0.02, 0.04}, {0, 0.04}}, 0,
        {tip.x + cfg.ball_radius + 0.0005, tip.y, 0});
    scara::Plant p(cfg, &wall);
    p.reset(1, q0);
    scara::DriveCommand c[2];
    for (int k = 0; k < 800; ++k) {
      spring_cmd(p, {tip.x + 0.003, tip.y}, 1e4, 200, c);
      p.step_1ms(c);
    }
    double sx = counts_to_n(cfg, p.sample().force[0]), sy = counts_to_n(cfg, p.sample().force[1]);
    const scara::GroundTruth& g = p.truth();
    note(fmt("yaw %.0f: contact force on probe (%.2f, %.2f) N, sensor reads (%.2f, ", yaw, g.contact_force.x, g.contact_force.y, sx) + fmt("%.2f) N", sy));
    REQUIRE(g.in_contact);
    CHECK(g.contact_force.x < -5);
    if (yaw == 0) {
      CHECK_NEAR(sx, g.contact_force.x, 0.3);
      CHECK_NEAR(sy, 0.0, 0.3);
    } else {
      CHECK_NEAR(sy, -g.contact_force.x, 0.3);  // frame 0 -x is sensor +y when yawed +90°
      CHECK_NEAR(sx, 0.0, 0.3);
    }
  }
}
