/* fix brake/contacts: see fix_brake_contacts.h. */

#include "fix_brake_contacts.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_wall_gran.h"
#include "force.h"
#include "gran_sub_mod_normal_brake.h"
#include "granular_model.h"
#include "modify.h"
#include "pair_granular.h"
#include "tokenizer.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using Granular_NS::GranularModel;

FixBrakeContacts::FixBrakeContacts(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), reduced(false), steps(0)
{
  vector_flag = 1;
  size_vector = NSUMS;
  global_freq = 1;
  extvector = 1;
  std::fill(local, local + NSUMS, 0.0);
  std::fill(total, total + NSUMS, 0.0);
  if (narg == 5 && strcmp(arg[3], "history") == 0) read_history(arg[4]);
  else if (narg != 3) error->all(FLERR, "fix brake/contacts: usage: fix ID group brake/contacts [history FILE]");
}

int FixBrakeContacts::setmask()
{
  return PRE_FORCE;
}

FixBrakeContacts::~FixBrakeContacts()
{
  for (auto law : laws) law->fix = nullptr;
}

void FixBrakeContacts::init()
{
  // serve every brake sub-model of this run: those of pair granular and of the granular walls
  if (modify->get_fix_by_style("^brake/contacts$").size() > 1) error->all(FLERR, "fix brake/contacts: define it once");
  // with newton off a pair across two ranks is computed on both: its energies would count twice
  if (!force->newton_pair) error->all(FLERR, "fix brake/contacts: needs newton on (the default)");
  for (auto law : laws) law->fix = nullptr;
  laws.clear();
  std::vector<GranularModel *> models;
  if (auto pair = dynamic_cast<PairGranular *>(force->pair_match("granular", 1)))
    models.insert(models.end(), pair->models_list, pair->models_list + pair->nmodels);
  for (auto fix : modify->get_fix_by_style("^wall/gran"))
    if (auto wall = dynamic_cast<FixWallGran *>(fix)) models.push_back(wall->model);
  for (auto model : models)
    if (auto law = dynamic_cast<Granular_NS::GranSubModNormalBrake *>(model->normal_model)) {
      law->fix = this;
      laws.push_back(law);
    }
  if (laws.empty()) error->all(FLERR, "fix brake/contacts: no pair granular or wall/gran uses the brake model");
}

void FixBrakeContacts::read_history(const std::string &file)
{
  // rank 0 reads, every rank gets the whole table (a contact may be computed on any of them)
  std::vector<double> rows;
  if (comm->me == 0) {
    std::ifstream in(file);
    if (!in) error->one(FLERR, "fix brake/contacts: cannot read history file {}", file);
    std::string line;
    for (int number = 1; std::getline(in, line); number++) {
      ValueTokenizer words(utils::trim_comment(line));
      if (!words.has_next()) continue;
      try {
        const double a = words.next_bigint(), b = words.next_bigint();
        const double d_max = words.next_double(), E_p = words.next_double();
        if (words.has_next() || !(d_max > 0) || !(E_p >= 0) || b == 0 || a <= 0) throw TokenizerException("", "");
        rows.insert(rows.end(), {a, b, d_max, E_p});
      } catch (TokenizerException &) {
        error->one(FLERR, "fix brake/contacts: {} line {}: expected 'tag_i tag_j d_max E_p' with d_max > 0, "
                   "E_p >= 0 and tag_j < 0 for a wall, got '{}'", file, number, utils::trim(line));
      }
    }
  }
  bigint count = rows.size();
  MPI_Bcast(&count, 1, MPI_LMP_BIGINT, 0, world);
  rows.resize(count);
  MPI_Bcast(rows.data(), count, MPI_DOUBLE, 0, world);
  for (std::size_t k = 0; k < rows.size(); k += 4) {
    const tagint a = tagint(rows[k]), b = tagint(rows[k + 1]);
    const uint64_t key = b < 0 ? (uint64_t(a) << 32) | uint32_t(b)
                               : (uint64_t(std::min(a, b)) << 32) | uint32_t(std::max(a, b));
    start[key] = {rows[k + 2], rows[k + 3]};
  }
}

uint64_t FixBrakeContacts::key_of(const GranularModel *gm) const
{
  // fix wall/gran gives no atom index: its velocity pointer into LAMMPS's contiguous v array does
  const int i = gm->contact_type == Granular_NS::WALL ? int((gm->vi - atom->v[0]) / 3) : gm->i;
  const tagint a = atom->tag[i];
  if (gm->contact_type == Granular_NS::PAIR) {
    const tagint b = atom->tag[gm->j];
    return (uint64_t(std::min(a, b)) << 32) | uint32_t(std::max(a, b));
  }
  // a wall, named by the side of the granule it pushes from: its normal points into the channel
  const bool along_x = std::fabs(gm->nx[0]) >= std::fabs(gm->nx[1]);
  const tagint wall = along_x ? (gm->nx[0] > 0 ? -1 : -2) : (gm->nx[1] > 0 ? -3 : -4);
  return (uint64_t(a) << 32) | uint32_t(wall);
}

bool FixBrakeContacts::start_history(const GranularModel *gm, double &d_max, double &E_p)
{
  if (start.empty()) return false;
  const auto found = start.find(key_of(gm));
  if (found == start.end()) return false;
  d_max = found->second.first;
  E_p = found->second.second;
  if (gm->history_update) local[CLAIMED] += 1;    // counted once: the setup's pass stores nothing
  return true;
}

void FixBrakeContacts::add(double elastic_energy, bool yielded, double dissipated)
{
  local[DISSIPATED] += dissipated;
  local[ELASTIC] += elastic_energy;
  local[CONTACTS] += 1;
  local[YIELDED] += yielded;
}

void FixBrakeContacts::new_step()
{
  local[ELASTIC] = local[CONTACTS] = local[YIELDED] = 0;
  reduced = false;
}

void FixBrakeContacts::setup_pre_force(int)
{
  new_step();
}

void FixBrakeContacts::pre_force(int)
{
  new_step();
  // the history file is for the contacts of the first step: forget it after that step
  if (++steps == 2) start.clear();
}

double FixBrakeContacts::compute_vector(int n)
{
  if (!reduced) {
    MPI_Allreduce(local, total, NSUMS, MPI_DOUBLE, MPI_SUM, world);
    reduced = true;
  }
  return total[n];
}
