/* Brake's elastoplastic normal contact law in LAMMPS: see gran_sub_mod_normal_brake.h and
   docs/model.md section 2. The arithmetic is brake_law.hpp, the YADE plugin's (contact_law/Brake.cpp),
   so that the two engines differ only by the overlaps they are given; this file is LAMMPS's glue:
   coefficients, their mixing, and the contact's history slots. */

#include "gran_sub_mod_normal_brake.h"

#include "error.h"
#include "fix_brake_contacts.h"
#include "granular_model.h"

#include <algorithm>
#include <limits>

using namespace LAMMPS_NS;
using namespace Granular_NS;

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
  // the plugin's checks and words; density is the data file's
  auto refuse = [this](const char *name, const std::string &rule, double value) {
    error->all(FLERR, "brake: {} must {}, got {:.17g}", name, rule, value);
  };
  brake_law::check_elastic(Emod, poiss, refuse);
  brake_law::check_plastic(sigma_y, n, p0, refuse);
  // a wall is the same material (R* = R there), so pairs and walls have the same E*
  scales = brake_law::scales_of(brake_law::effective_modulus(Emod, poiss, Emod, poiss), sigma_y, n, p0);
}

void GranSubModNormalBrake::mix_coeffs(double *icoeffs, double *jcoeffs)
{
  // unlike materials: E* of the two, held as (E, nu) = (2 E*, 0) so that coeffs_to_local finds it
  // again; the softer material sets sigma_y, n, p0
  const double *soft = brake_law::first_is_softer(icoeffs[2], jcoeffs[2]) ? icoeffs : jcoeffs;
  if (std::equal(icoeffs, icoeffs + num_coeffs, jcoeffs)) {
    std::copy(icoeffs, icoeffs + num_coeffs, coeffs);
  } else {
    coeffs[0] = 2 * brake_law::effective_modulus(icoeffs[0], icoeffs[1], jcoeffs[0], jcoeffs[1]);
    coeffs[1] = 0.0;
    std::copy(soft + 2, soft + 5, coeffs + 2);
  }
  mixed = 1;
  coeffs_to_local();
}

/* ---------------------------------------------------------------------- */

double GranSubModNormalBrake::calculate_forces()
{
  const double d = gm->delta;
  const double *slots = gm->history + history_index;
  // a flat wall has infinite radius (R* = R there)
  const double R_star = brake_law::effective_radius(
      gm->radi, gm->contact_type == PAIR ? gm->radj : std::numeric_limits<double>::infinity());
  const bool first = slots[SEEN] == 0;    // a contact met for the first time: virgin, or handed its history
  const double plastic_coeff =    // the one pow() of the contact's life
      first ? brake_law::plastic_coeff(scales, brake_law::plastic_radius(scales, R_star)) : slots[PLASTIC_COEFF];
  const brake_law::Pair p = brake_law::pair_of(scales, R_star, plastic_coeff);
  brake_law::History h{slots[D_MAX], slots[F_MAX], slots[D_R], slots[R_BAR], slots[W_L], slots[E_P]};
  double d_max, E_p;
  if (first && fix && fix->start_history(gm, d_max, E_p)) h = brake_law::loaded_before(p, d_max, E_p);
  const brake_law::Response step = brake_law::respond(p, d, h);

  if (gm->history_update) {
    const double kept[NSLOTS] = {1.0, plastic_coeff, h.d_max, h.F_max, h.d_R, h.R_bar, h.W_L, h.E_p};
    std::copy(kept, kept + NSLOTS, gm->history + history_index);
  }
  if (fix)
    fix->add(brake_law::elastic_energy(step.F, d, h.d_R), brake_law::yielded(p, h),
             gm->history_update ? step.dE_p : 0.0);
  return step.F;
}
