/* Brake's elastoplastic normal contact law as a normal sub-model of LAMMPS's granular framework,
   for pair granular and fix wall/gran alike (docs/model.md section 2; the YADE plugin is
   contact_law/Brake.cpp, the numpy reference contact_law/brake.py).

     pair_coeff * * brake E nu sigma_y n p0 damping mass_velocity tangential linear_nohistory 0 0

   Each contact keeps its loading history (largest overlap, its force, the residual overlap, the
   deformed radius, the work of the virgin curve and the plastic energy). fix brake/contacts, when
   defined, hands contacts their history at the start of a run and sums E_p, U and the contacts. */

#ifdef GRAN_SUB_MOD_CLASS
// clang-format off
GranSubModStyle(brake,GranSubModNormalBrake,NORMAL);
// clang-format on
#else

#ifndef GRAN_SUB_MOD_NORMAL_BRAKE_H
#define GRAN_SUB_MOD_NORMAL_BRAKE_H

#include "gran_sub_mod_normal.h"

namespace LAMMPS_NS {
class FixBrakeContacts;

namespace Granular_NS {

  class GranSubModNormalBrake : public GranSubModNormal {
   public:
    GranSubModNormalBrake(class GranularModel *, class LAMMPS *);
    void coeffs_to_local() override;
    void mix_coeffs(double *, double *) override;
    double calculate_forces() override;

    // the history of one contact, in the order of its slots
    enum Slot { SEEN, PLASTIC_COEFF, D_MAX, F_MAX, D_R, R_BAR, W_L, E_P, NSLOTS };

    // The constants of a contact of effective radius R_star, and its laws.
    struct Pair {
      double E_star, R_star, kno, d_y, F_y, d_p, plastic_coeff, n;
      double hertz(double d) const;
      double loading(double d) const;
      double loading_work(double from, double F_from, double to, double F_to) const;
      void load_to(double d, double *h) const;     // move the virgin history h to d >= d_max
      void start_at(double d_max, double E_p, double *h) const;    // a history loaded before
    };
    Pair pair_of(double R_star, const double *history) const;
    double plastic_coeff_of(double R_star) const;    // pi p0 / a_p^(n-2)

    FixBrakeContacts *fix;    // set by fix brake/contacts while it serves this model

   protected:
    double E_star, sigma_y, n, p0;
    double yield_pow, plastic_factor;    // d_y 0.3842 / R*, d_p / R*
    int mixed;
  };

}    // namespace Granular_NS
}    // namespace LAMMPS_NS

#endif
#endif
