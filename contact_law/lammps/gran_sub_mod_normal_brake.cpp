/* Brake's elastoplastic normal contact law in LAMMPS: see gran_sub_mod_normal_brake.h and
   docs/model.md section 2. The arithmetic follows the YADE plugin (contact_law/Brake.cpp) line for
   line, so that the two engines differ only by the overlaps they are given. */

#include "gran_sub_mod_normal_brake.h"

#include "error.h"
#include "fix_brake_contacts.h"
#include "granular_model.h"
#include "math_const.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;
using namespace Granular_NS;
using MathConst::MY_PI;

// d_y = R*/0.3842 (pi sigma_y / (2 E*))^2 (contact_law/brake.py YIELD_CONSTANT)
static constexpr double YIELD_CONSTANT = 0.3842;

GranSubModNormalBrake::GranSubModNormalBrake(GranularModel *gm, LAMMPS *lmp) :
    GranSubModNormal(gm, lmp), fix(nullptr), mixed(0)
{
  material_properties = 1;
  num_coeffs = 5;    // E, nu, sigma_y, n, p0
  size_history = NSLOTS;
  // the history holds scalars only: kept as it is when LAMMPS swaps a pair's atoms
  nondefault_history_transfer = 1;
  transfer_history_factor = new double[size_history];
  std::fill(transfer_history_factor, transfer_history_factor + size_history, 1.0);
}

void GranSubModNormalBrake::coeffs_to_local()
{
  Emod = coeffs[0];
  poiss = coeffs[1];
  sigma_y = coeffs[2];
  n = coeffs[3];
  p0 = coeffs[4];
  damp = 0.0;
  // the plugin's checks and words (BrakeMat::check); density is the data file's
  auto refuse = [this](const char *name, const std::string &rule, double value) {
    error->all(FLERR, "brake: {} must {}, got {:.17g}", name, rule, value);
  };
  if (!(Emod > 0)) refuse("young", "be > 0 Pa", Emod);
  if (!(poiss > -1 && poiss < 0.5)) refuse("poisson", "lie in (-1, 0.5)", poiss);
  if (!(sigma_y > 0)) refuse("sigma_y", "be > 0 Pa", sigma_y);
  if (!(n >= 2)) refuse("n", "be >= 2 (Meyer exponent)", n);
  const double p0_min = sigma_y / (3 * std::sqrt(YIELD_CONSTANT));
  if (!(p0 > p0_min))
    refuse("p0", fmt::format("exceed sigma_y/(3 sqrt(0.3842)) = {:.6g} Pa so that d_p > d_y", p0_min), p0);

  // a wall is the same material (R* = R there): E* = 1 / (2 (1 - nu^2) / E) for pairs and walls
  E_star = 1 / ((1 - poiss * poiss) / Emod + (1 - poiss * poiss) / Emod);
  yield_pow = std::pow(MY_PI * sigma_y / (2 * E_star), 2);
  plastic_factor = std::pow(3 * MY_PI * p0 / (2 * E_star), 2);
}

void GranSubModNormalBrake::mix_coeffs(double *icoeffs, double *jcoeffs)
{
  // unlike materials: 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j, held as (E, nu) = (2 E*, 0) so
  // that coeffs_to_local finds it again; the softer material (lower sigma_y) sets sigma_y, n, p0
  const double *soft = icoeffs[2] <= jcoeffs[2] ? icoeffs : jcoeffs;
  if (std::equal(icoeffs, icoeffs + num_coeffs, jcoeffs)) {
    std::copy(icoeffs, icoeffs + num_coeffs, coeffs);
  } else {
    coeffs[0] = 2 * mix_stiffnessE(icoeffs[0], jcoeffs[0], icoeffs[1], jcoeffs[1]);
    coeffs[1] = 0.0;
    std::copy(soft + 2, soft + 5, coeffs + 2);
  }
  mixed = 1;
  coeffs_to_local();
}

/* ---------------------------------------------------------------------- */

double GranSubModNormalBrake::plastic_coeff_of(double R_star) const
{
  const double a_p = std::sqrt(2 * R_star * (plastic_factor * R_star));    // sqrt(2 R* d_p)
  return MY_PI * p0 / std::pow(a_p, n - 2);
}

GranSubModNormalBrake::Pair GranSubModNormalBrake::pair_of(double R_star, const double *h) const
{
  Pair p;
  p.E_star = E_star;
  p.R_star = R_star;
  p.n = n;
  p.kno = 4. / 3. * E_star * std::sqrt(R_star);
  p.d_y = R_star / YIELD_CONSTANT * yield_pow;
  p.F_y = p.hertz(p.d_y);
  p.d_p = plastic_factor * R_star;
  p.plastic_coeff = h[PLASTIC_COEFF];
  return p;
}

double GranSubModNormalBrake::Pair::hertz(double d) const
{
  return kno * d * std::sqrt(d);
}

double GranSubModNormalBrake::Pair::loading(double d) const
{
  const double F_H = hertz(d);
  if (d <= d_y) return F_H;
  const double S = 1 / std::cosh((n - 1) * (d - d_y) / (d_p - d_y));
  const double a = std::sqrt((2 - S) * R_star * d);
  const double blend = S * F_H + (1 - S) * plastic_coeff * std::pow(a, n);
  return std::min(F_H, blend);    // the blend overshoots Hertz just past d_y
}

double GranSubModNormalBrake::Pair::loading_work(double from, double F_from, double to, double F_to) const
{
  // composite Simpson, panels no wider than a tenth of the lower end (as the plugin)
  const int panels = int(std::min(10000.0, std::max(1.0, std::ceil((to - from) / (0.1 * from)))));
  const double h = (to - from) / panels;
  double sum = F_from + F_to;
  for (int i = 0; i < panels; i++) {
    sum += 4 * loading(from + (i + 0.5) * h);
    if (i > 0) sum += 2 * loading(from + i * h);
  }
  return sum * h / 6;
}

void GranSubModNormalBrake::Pair::load_to(double d, double *h) const
{
  const double F_L = loading(d);
  if (d <= d_y) {
    h[W_L] = 0.4 * F_L * d;
    h[D_R] = 0;
    h[R_BAR] = R_star;
  } else {
    if (h[D_MAX] < d_y) h[W_L] = 0.4 * F_y * d_y + loading_work(d_y, F_y, d, F_L);
    else h[W_L] += loading_work(h[D_MAX], h[F_MAX], d, F_L);
    h[D_R] = d * (1 - F_L / hertz(d));
    h[R_BAR] = 9 * F_L * F_L / (16 * E_star * E_star * std::pow(d - h[D_R], 3));
  }
  h[D_MAX] = d;
  h[F_MAX] = F_L;
}

void GranSubModNormalBrake::Pair::start_at(double d_max, double E_p, double *h) const
{
  // F_max, d_R and R_bar follow from d_max; W_L from E_p = W_L - 2/5 F_max (d_max - d_R)
  h[D_MAX] = 0;
  load_to(d_max, h);
  h[E_P] = E_p;
  h[W_L] = E_p + 0.4 * h[F_MAX] * (h[D_MAX] - h[D_R]);
}

/* ---------------------------------------------------------------------- */

double GranSubModNormalBrake::calculate_forces()
{
  const double d = gm->delta;
  double h[NSLOTS];
  std::copy(gm->history + history_index, gm->history + history_index + NSLOTS, h);
  // R* = 1/(1/R_i + 1/R_j), a flat wall's 1/R_j being 0 (the plugin's arithmetic, to the last bit)
  const double R_star = 1 / (1 / gm->radi + (gm->contact_type == PAIR ? 1 / gm->radj : 0.0));
  if (h[SEEN] == 0) {    // a contact met for the first time: virgin, or handed its history
    h[SEEN] = 1;
    h[PLASTIC_COEFF] = plastic_coeff_of(R_star);    // the one pow() of the contact's life
    double d_max, E_p;
    if (fix && fix->start_history(gm, d_max, E_p)) pair_of(R_star, h).start_at(d_max, E_p, h);
  }
  const Pair p = pair_of(R_star, h);

  double F, dE_p = 0;
  if (d >= h[D_MAX]) {
    p.load_to(d, h);
    F = h[F_MAX];
    // E_p is monotone in d_max; max() only stops round-off from running it backwards
    const double E_p = std::max(h[E_P], h[W_L] - 0.4 * h[F_MAX] * (h[D_MAX] - h[D_R]));
    dE_p = E_p - h[E_P];
    h[E_P] = E_p;
  } else {
    const double gap = d - h[D_R];
    F = gap > 0 ? 4. / 3. * E_star * std::sqrt(h[R_BAR]) * gap * std::sqrt(gap) : 0;
  }

  if (gm->history_update) std::copy(h, h + NSLOTS, gm->history + history_index);
  if (fix) fix->add(0.4 * F * std::max(d - h[D_R], 0.0), h[D_MAX] > p.d_y, gm->history_update ? dE_p : 0.0);
  return F;
}
