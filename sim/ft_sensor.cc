// F/T sensor front end and DSP stage: ADC at dsp.rate_hz with bias, seeded Gaussian noise and
// 16-bit quantization; 2nd-order Butterworth low-pass (bilinear transform with pre-warping,
// transposed direct form II in double, as a floating-point DSP board would run it);
// decimation; 16-bit output register that the 1 kHz read-out picks up asynchronously.
#include <cmath>

#include "plant.h"

namespace scara {

namespace {
constexpr double kPi = 3.14159265358979323846;

uint64_t splitmix64(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

int16_t quantize16(double v, double lsb) {
  double c = std::nearbyint(v / lsb);
  if (c > 32767) c = 32767;
  if (c < -32768) c = -32768;
  return static_cast<int16_t>(c);
}
}  // namespace

FtDsp::FtDsp(const PlantConfig& cfg, uint64_t seed)
    : lsb_(cfg.ft_range / 32768.0),
      noise_(cfg.ft_noise_std),
      bias_{cfg.ft_bias[0], cfg.ft_bias[1]},
      dec_(cfg.dsp_decimation),
      rng_(seed ^ 0x5DEECE66DULL) {
  double K = std::tan(kPi * cfg.dsp_cutoff_hz / cfg.dsp_rate_hz);
  double n = 1.0 / (1.0 + std::sqrt(2.0) * K + K * K);
  c_[0] = K * K * n;
  c_[1] = 2 * c_[0];
  c_[2] = c_[0];
  c_[3] = 2 * (K * K - 1) * n;
  c_[4] = (1 - std::sqrt(2.0) * K + K * K) * n;
  // the sensor has been powered for a while: filter in steady state at the bias
  for (int a = 0; a < 2; ++a) {
    double x = quantize16(bias_[a], lsb_) * lsb_;
    z_[a][1] = c_[2] * x - c_[4] * x;
    z_[a][0] = c_[1] * x - c_[3] * x + z_[a][1];
    raw_[a] = quantize16(bias_[a], lsb_);
    out_[a] = raw_[a];
  }
}

double FtDsp::next_gauss() {
  // Box-Muller on 53-bit uniforms from splitmix64: portable and seedable
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  double u1 = (static_cast<double>(splitmix64(rng_) >> 11) + 1.0) * (1.0 / 9007199254740993.0);
  double u2 = static_cast<double>(splitmix64(rng_) >> 11) * (1.0 / 9007199254740992.0);
  double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2 * kPi * u2);
  have_spare_ = true;
  return r * std::cos(2 * kPi * u2);
}

void FtDsp::adc_sample(const double f[2]) {
  double y[2];
  for (int a = 0; a < 2; ++a) {
    raw_[a] = quantize16(f[a] + bias_[a] + noise_ * next_gauss(), lsb_);
    double x = raw_[a] * lsb_;
    y[a] = c_[0] * x + z_[a][0];
    z_[a][0] = c_[1] * x - c_[3] * y[a] + z_[a][1];
    z_[a][1] = c_[2] * x - c_[4] * y[a];
  }
  if (++dec_count_ >= dec_) {
    dec_count_ = 0;
    out_[0] = quantize16(y[0], lsb_);
    out_[1] = quantize16(y[1], lsb_);
    ++index_;
  }
}

}  // namespace scara
