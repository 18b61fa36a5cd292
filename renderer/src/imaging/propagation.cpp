#include "imaging/propagation.h"

#include <cmath>
#include <stdexcept>

namespace sonar {

double francois_garrison_db_per_km(double f, double T, double S, double D, double pH) {
  const double c = 1412.0 + 3.21 * T + 1.19 * S + 0.0167 * D;  // sound speed, m/s
  const double f2 = f * f;
  // Boric acid.
  const double A1 = 8.86 / c * std::pow(10.0, 0.78 * pH - 5.0);
  const double f1 = 2.8 * std::sqrt(S / 35.0) * std::pow(10.0, 4.0 - 1245.0 / (T + 273.0));
  // Magnesium sulphate.
  const double A2 = 21.44 * S / c * (1.0 + 0.025 * T);
  const double P2 = 1.0 - 1.37e-4 * D + 6.2e-9 * D * D;
  const double fm = 8.17 * std::pow(10.0, 8.0 - 1990.0 / (T + 273.0)) / (1.0 + 0.0018 * (S - 35.0));
  // Pure water (viscosity).
  const double A3 = T <= 20.0 ? 4.937e-4 - 2.59e-5 * T + 9.11e-7 * T * T - 1.50e-8 * T * T * T
                              : 3.964e-4 - 1.146e-5 * T + 1.45e-7 * T * T - 6.5e-10 * T * T * T;
  const double P3 = 1.0 - 3.83e-5 * D + 4.9e-10 * D * D;
  return A1 * f1 * f2 / (f1 * f1 + f2) + A2 * P2 * fm * f2 / (fm * fm + f2) + A3 * P3 * f2;
}

double absorption_db_per_m(const PropagationParams& p) {
  if (p.absorption_db_per_m > 0.0) return p.absorption_db_per_m;
  if (p.frequency_khz > 0.0)
    return francois_garrison_db_per_km(p.frequency_khz, p.temperature_c, p.salinity_ppt, p.depth_m, p.ph) / 1000.0;
  return 0.0;
}

double propagation_loss(const SonarDescription& d, double r) {
  const double db = 20.0 * d.propagation.spreading_exponent * std::log10(r) + 2.0 * absorption_db_per_m(d.propagation) * r;
  return std::pow(10.0, -db / 10.0);
}

double tvg_gain(const SonarDescription& d, double r) {
  const double db = d.tvg.spreading_db_per_decade * std::log10(r) + 2.0 * d.tvg.absorption_db_per_m * r;
  return std::pow(10.0, db / 10.0);
}

namespace {

bool has_loss(const SonarDescription& d) {
  return d.propagation.spreading_exponent > 0.0 || absorption_db_per_m(d.propagation) > 0.0;
}
bool has_tvg(const SonarDescription& d) {
  return d.tvg.spreading_db_per_decade > 0.0 || d.tvg.absorption_db_per_m > 0.0;
}

template <class Gain>
std::vector<float> per_row(const SonarDescription& d, Gain gain) {
  const int M = d.range_bins;
  const double bin = (d.range_max_m - d.range_min_m) / M;
  std::vector<float> out(static_cast<std::size_t>(M));
  for (int m = 1; m <= M; ++m)  // float: a gain past float's range saturates the pixel (+inf) or empties it
    out[static_cast<std::size_t>(bin_row(m, M))] = static_cast<float>(gain(d.range_min_m + (m - 0.5) * bin));
  return out;
}

}  // namespace

std::vector<float> row_losses(const SonarDescription& d) {
  if (!has_loss(d)) return {};
  return per_row(d, [&](double r) { return propagation_loss(d, r); });
}

std::vector<float> row_tvg_gains(const SonarDescription& d) {
  if (!has_tvg(d)) return {};
  return per_row(d, [&](double r) { return tvg_gain(d, r); });
}

std::vector<float> row_gains(const SonarDescription& d) {
  if (!has_loss(d) && !has_tvg(d)) return {};
  return per_row(d, [&](double r) { return propagation_loss(d, r) * tvg_gain(d, r); });
}

void apply_row_gains(const std::vector<float>& gains, IntensityImage& image) {
  if (gains.empty()) return;
  if (gains.size() != static_cast<std::size_t>(image.rows))
    throw std::invalid_argument("apply_row_gains: " + std::to_string(gains.size()) + " gains for " +
                                std::to_string(image.rows) + " rows");
  for (int r = 0; r < image.rows; ++r) {
    float* row = image.values.data() + static_cast<std::size_t>(r) * image.cols;
    const float g = gains[static_cast<std::size_t>(r)];
    for (int c = 0; c < image.cols; ++c) row[c] *= g;
  }
}

}  // namespace sonar
