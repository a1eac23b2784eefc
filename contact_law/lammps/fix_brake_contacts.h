/* The contacts of Brake's law (gran_sub_mod_normal_brake.h) as one LAMMPS fix:

     fix ID all brake/contacts [history FILE]

   history FILE: the contacts' loading history at the start of the run, one contact per line,
   "tag_i tag_j d_max E_p" (m, J); a wall is tag_j = -1 (the wall below x), -2 (above x), -3
   (below y), -4 (above y). A contact touching at the first step takes its line's history, any
   other starts virgin; after the first step the file is forgotten.
   Its global vector, summed over all ranks: [1] the plastic energy dissipated since the fix was
   defined, contacts since separated included (J); [2] the elastic energy of the contacts of this
   step (J); [3] the contacts of this step; [4] those loaded past their yield overlap; [5] the lines
   of the history file that a contact took. */

#ifdef FIX_CLASS
// clang-format off
FixStyle(brake/contacts,FixBrakeContacts);
// clang-format on
#else

#ifndef LMP_FIX_BRAKE_CONTACTS_H
#define LMP_FIX_BRAKE_CONTACTS_H

#include "fix.h"

#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace LAMMPS_NS {
namespace Granular_NS {
  class GranularModel;
  class GranSubModNormalBrake;
}

class FixBrakeContacts : public Fix {
 public:
  FixBrakeContacts(class LAMMPS *, int, char **);
  ~FixBrakeContacts() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void pre_force(int) override;
  double compute_vector(int) override;

  // the history of the contact now in gm, if the history file has it and the run is at its start
  bool start_history(const Granular_NS::GranularModel *gm, double &d_max, double &E_p);
  void add(double elastic_energy, bool yielded, double dissipated);

 private:
  enum { DISSIPATED, ELASTIC, CONTACTS, YIELDED, CLAIMED, NSUMS };
  std::unordered_map<uint64_t, std::pair<double, double>> start;    // key -> (d_max, E_p)
  double local[NSUMS], total[NSUMS];
  std::vector<Granular_NS::GranSubModNormalBrake *> laws;    // the brake sub-models it serves
  bool reduced;
  int steps;
  void read_history(const std::string &file);
  void new_step();
  uint64_t key_of(const Granular_NS::GranularModel *gm) const;
};

}    // namespace LAMMPS_NS

#endif
#endif
