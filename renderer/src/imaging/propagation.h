#pragma once
// Two-way propagation loss and the sonar's time-varying gain (TVG), per
// range bin (the description's `propagation` and `tvg` blocks).
//
// Convention: intensities are powers, ranges r in metres, referred to 1 m.
// A scatterer at range r returns, relative to one at 1 m,
//   loss(r) = (r / 1 m)^(-2 n) * 10^(-2 alpha r / 10)
// (n the one-way spreading exponent of the intensity, alpha the one-way
// absorption in dB/m; in decibels TL = 2 (10 n log10 r + alpha r): 40 log r
// + 2 alpha r for spherical spreading). The sonar's TVG raises the power
// received from range r by
//   tvg(r) = 10^((X log10(r / 1 m) + 2 alpha_tvg r) / 10),
// the "X log R + 2 alpha R" of sonar manuals; X = 20 n and alpha_tvg = alpha
// give loss * tvg = 1. Each range bin takes the values at its centre range
// (a bin's width is a small fraction of its range), computed once per run.
#include <vector>

#include "imaging/image_formation.h"
#include "sonar/sonar_description.h"

namespace sonar {

// Francois & Garrison (1982): R. E. Francois and G. R. Garrison, "Sound
// absorption based on ocean measurements. Part II: Boric acid contribution
// and equation for total absorption", J. Acoust. Soc. Am. 72(6), 1879-1890
// (Part I: 72(3), 896-907). Boric acid and magnesium sulphate relaxations
// and pure water's viscosity; fitted from 200 Hz to 1 MHz. Returns dB/km
// (one way) at frequency f (kHz), temperature (deg C), salinity (ppt),
// depth (m) and pH.
double francois_garrison_db_per_km(double f_khz, double temperature_c, double salinity_ppt, double depth_m,
                                   double ph);

// The one-way absorption alpha (dB/m) of the description's water: the given
// propagation.absorption_db_per_m, or Francois & Garrison at
// propagation.frequency_khz, or 0.
double absorption_db_per_m(const PropagationParams& p);

// loss(r) and tvg(r) above, at range r > 0 (m).
double propagation_loss(const SonarDescription& d, double range_m);
double tvg_gain(const SonarDescription& d, double range_m);

// Per image row (row 0 = the farthest bin, as IntensityImage), at the bins'
// centre ranges. Empty when the description asks for none (the default: the
// paper's model has no propagation loss), so that nothing is done.
std::vector<float> row_losses(const SonarDescription& d);
std::vector<float> row_tvg_gains(const SonarDescription& d);
// Both in one (for noise models without a receiver stage, the paper's:
// the TVG acts on the echo alone). Empty when both are.
std::vector<float> row_gains(const SonarDescription& d);

// Multiplies every pixel of row r by gains[r] (no-op when gains is empty).
void apply_row_gains(const std::vector<float>& gains, IntensityImage& image);

}  // namespace sonar
