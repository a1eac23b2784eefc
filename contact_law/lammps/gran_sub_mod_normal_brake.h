/* Brake's elastoplastic normal contact law as a normal sub-model of LAMMPS's granular framework,
   for pair granular and fix wall/gran alike (docs/model.md section 2). The law's arithmetic is
   brake_law.hpp (contact_law/brake_law.hpp, copied beside this file by setup/build_lammps.sh),
   shared with the YADE plugin (contact_law/Brake.cpp); the numpy reference is contact_law/brake.py.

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

#include "brake_law.hpp"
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

    FixBrakeContacts *fix;    // set by fix brake/contacts while it serves this model

   protected:
    double sigma_y, n, p0;
    brake_law::Scales scales;    // what every contact of this type pair shares, whatever its R*
    int mixed;
  };

}    // namespace Granular_NS
}    // namespace LAMMPS_NS

#endif
#endif
