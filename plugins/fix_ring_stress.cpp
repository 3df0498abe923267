/* fix ring/stress: interval means of the translational, collisional and gravitational momentum-flux tensors; see
 * fix_ring_stress.h for the definitions, units and syntax. */

#include "fix_ring_stress.h"
#include "respa_keyword.h"
#include "ringlmp_physics.h"

#include "atom.h"
#include "compute.h"
#include "error.h"
#include "force.h"
#include "kspace.h"
#include "modify.h"
#include "pair.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

FixRingStress::FixRingStress(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), omega_orbit(0.0), interval(1), outer_level(0), gravity_every(1), contact_every(1),
    contact_steps_per_step(1), counted_step(-1), inner_count(0), sampling(true), interval_open(false), pair_sample(nullptr), use_respa(false), fused_contact(false),
    gravity_pair(nullptr), fused_sum(nullptr), virial_request(nullptr)
{
  if (narg < 5) error->all(FLERR, "Illegal fix ring/stress command: expected 'fix ID group ring/stress Omega N ...'");
  omega_orbit = utils::numeric(FLERR, arg[3], false, lmp);
  if (!(omega_orbit > 0.0)) error->all(FLERR, "Fix ring/stress: Omega must be > 0, got {}", arg[3]);
  interval = utils::inumeric(FLERR, arg[4], false, lmp);
  if (interval < 1) error->all(FLERR, "Fix ring/stress: the output interval N must be >= 1, got {}", arg[4]);
  auto is_keyword = [](const char *word) {
    return strcmp(word, "contact") == 0 || strcmp(word, "gravity") == 0 || strcmp(word, "respa") == 0 ||
        strcmp(word, "gravity_every") == 0 || strcmp(word, "contact_every") == 0;
  };
  int iarg = 5;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "contact") == 0) {
      iarg++;
      while (iarg < narg && !is_keyword(arg[iarg])) contact_styles.emplace_back(arg[iarg++]);
      if (contact_styles.empty()) error->all(FLERR, "Fix ring/stress: keyword contact needs pair style names");
    } else if (strcmp(arg[iarg], "gravity") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Fix ring/stress: keyword gravity needs a pair style name");
      gravity_style = arg[iarg + 1];
      iarg += 2;
    } else if (strcmp(arg[iarg], "gravity_every") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Fix ring/stress: keyword gravity_every needs a number of steps");
      gravity_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (gravity_every < 1) error->all(FLERR, "Fix ring/stress: gravity_every must be >= 1, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "contact_every") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Fix ring/stress: keyword contact_every needs a number of steps");
      contact_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (contact_every < 1) error->all(FLERR, "Fix ring/stress: contact_every must be >= 1, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "respa") == 0) {
      iarg = ringlmp::read_respa_loop(lmp, "Fix ring/stress", narg, arg, iarg + 1, is_keyword, respa_loop);
    } else {
      error->all(FLERR, "Fix ring/stress: unknown keyword {} (allowed: contact, gravity, gravity_every, "
                 "contact_every, respa)", arg[iarg]);
    }
  }
  if (!atom->rmass_flag) error->all(FLERR, "Fix ring/stress requires per-atom masses (atom_style sphere)");
  fused_contact = contact_styles.size() == 1 && contact_styles[0] == "ring/contact";
  if (gravity_every > 1 && !contact_styles.empty() && !fused_contact)
    error->all(FLERR, "Fix ring/stress: gravity_every {} > 1 needs contact ring/contact (the LAMMPS virial of "
               "other contact styles is needed on every step)", gravity_every);
  if (contact_every > 1 && !fused_contact)
    error->all(FLERR, "Fix ring/stress: contact_every {} > 1 needs contact ring/contact (alone)", contact_every);

  vector_flag = 1;
  size_vector = NVALUES;
  global_freq = 1;
  extvector = 0;
  nevery = 1;

  // LAMMPS tallies the virial only on steps some compute pressure asks for: this one asks for every step, or
  // every gravity_every-th step and each interval's last
  if (!gravity_style.empty() || (!contact_styles.empty() && !fused_contact)) {
    virial_request_id = std::string(id) + "_virial_steps";
    modify->add_compute(virial_request_id + " all pressure NULL virial");
  }
  reset_sums();
  for (double &value : means) value = NAN;
}

FixRingStress::~FixRingStress()
{
  if (!virial_request_id.empty() && modify->get_compute_by_id(virial_request_id))
    modify->delete_compute(virial_request_id);
}

int FixRingStress::setmask()
{
  return POST_INTEGRATE | POST_INTEGRATE_RESPA | POST_FORCE | POST_FORCE_RESPA | FINAL_INTEGRATE_RESPA | END_OF_STEP;
}

void FixRingStress::init()
{
  use_respa = ringlmp::uses_respa(lmp, "Fix ring/stress", respa_loop);
  outer_level = (int) respa_loop.size();
  contact_steps_per_step = 1;
  for (int factor : respa_loop) contact_steps_per_step *= factor;

  contact_pairs.clear();
  fused_sum = nullptr;
  if (fused_contact) {
    Pair *pair = force->pair_match("ring/contact", 1, 0);
    int dim = 0;
    if (pair) fused_sum = (double *) pair->extract("collisional_stress", dim);
    if (!fused_sum) error->all(FLERR, "Fix ring/stress: pair style ring/contact (with its stress accumulator) not found");
    pair_sample = (int *) pair->extract("collisional_stress_sample", dim);
    if (!pair_sample) error->all(FLERR, "Fix ring/stress: this pair ring/contact cannot be sampled every J steps");
    *pair_sample = sampling ? 1 : 0;
  } else {
    for (const auto &style : contact_styles) {
      Pair *pair = force->pair_match(style, 1, 0);
      if (!pair) error->all(FLERR, "Fix ring/stress: contact pair style {} not found", style);
      contact_pairs.push_back(pair);
    }
  }
  gravity_pair = nullptr;
  if (!gravity_style.empty()) {
    gravity_pair = force->pair_match(gravity_style, 1, 0);
    if (!gravity_pair) error->all(FLERR, "Fix ring/stress: gravity pair style {} not found", gravity_style);
  }
  virial_request = virial_request_id.empty() ? nullptr : modify->get_compute_by_id(virial_request_id);
  if (!virial_request_id.empty() && !virial_request)
    error->all(FLERR, "Fix ring/stress: its compute {} was deleted", virial_request_id);
  if (!interval_open) reset_sums();
  interval_open = false;
}

void FixRingStress::post_run()
{
  interval_open = update->ntimestep < update->laststep && update->ntimestep % interval != 0;
}

void FixRingStress::reset_sums()
{
  for (int k = 0; k < 9; k++) kinetic_sum[k] = contact_sum[k] = gravity_pair_sum[k] = kspace_sum[k] = 0.0;
  contact_steps = gravity_steps = 0.0;
  if (fused_sum)
    for (int k = 0; k < 10; k++) fused_sum[k] = 0.0;
}

void FixRingStress::request_virial_next_step()
{
  if (!virial_request) return;
  const bigint next = update->ntimestep + 1;
  if (next % gravity_every == 0 || next % interval == 0 || next == update->laststep) virial_request->addstep(next);
}

void FixRingStress::setup(int /*vflag*/)
{
  request_virial_next_step();
}

// sum_i m v'_a v'_b with v' the velocity off the shear flow V_X = 1.5 Omega Y (six straight-line accumulators:
// this loop runs every sampled contact step)
void FixRingStress::add_kinetic()
{
  double **x = atom->x, **v = atom->v;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double shear_rate = RingLMP::SHEAR_RATE * omega_orbit;
  double kxx = 0.0, kxy = 0.0, kxz = 0.0, kyy = 0.0, kyz = 0.0, kzz = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = rmass[i];
    const double wx = v[i][0] - shear_rate * x[i][1], wy = v[i][1], wz = v[i][2];
    const double mwx = m * wx, mwy = m * wy;
    kxx += mwx * wx;
    kxy += mwx * wy;
    kxz += mwx * wz;
    kyy += mwy * wy;
    kyz += mwy * wz;
    kzz += m * wz * wz;
  }
  const double upper[9] = {kxx, kxy, kxz, kxy, kyy, kyz, kxz, kyz, kzz};
  for (int k = 0; k < 9; k++) kinetic_sum[k] += upper[k];
  contact_steps += 1.0;
}

// before the forces of a contact step (after its positions are updated): whether it is sampled, told to the pair.
// Contact steps are counted from step 0 of the LAMMPS clock, so a run resumed from a checkpoint samples the steps
// an uninterrupted one would.
void FixRingStress::start_contact_step()
{
  if (update->ntimestep != counted_step) {
    counted_step = update->ntimestep;
    inner_count = 0;
  }
  const bigint contact_step = (update->ntimestep - 1) * contact_steps_per_step + inner_count++;
  sampling = contact_step % contact_every == 0;
  if (pair_sample) *pair_sample = sampling ? 1 : 0;
}

void FixRingStress::post_integrate()
{
  if (!use_respa) start_contact_step();
}

void FixRingStress::post_integrate_respa(int ilevel, int /*iloop*/)
{
  if (ilevel == 0) start_contact_step();
}

// a LAMMPS virial xx yy zz xy xz yz as a symmetric 3x3 tensor added to sum
static void add_virial(const double *virial, double *sum)
{
  static const int index[9] = {0, 3, 4, 3, 1, 5, 4, 5, 2};
  for (int k = 0; k < 9; k++) sum[k] += virial[index[k]];
}

void FixRingStress::add_contact_virial()
{
  for (Pair *pair : contact_pairs)
    if (pair->vflag_global) add_virial(pair->virial, contact_sum);
}

// a sample on every step LAMMPS tallied the virial on (every gravity_every-th gravity evaluation, or every one)
void FixRingStress::add_gravity_virial()
{
  if (gravity_style.empty() || !gravity_pair->vflag_global) return;
  add_virial(gravity_pair->virial, gravity_pair_sum);
  if (force->kspace) add_virial(force->kspace->virial, kspace_sum);    // already summed over ranks by kspace
  gravity_steps += 1.0;
}

// Verlet: after all forces of a step
void FixRingStress::post_force(int /*vflag*/)
{
  if (update->setupflag) return;
  add_contact_virial();
  add_gravity_virial();
}

void FixRingStress::post_force_respa(int /*vflag*/, int ilevel, int /*iloop*/)
{
  if (update->setupflag) return;
  if (ilevel == 0) add_contact_virial();
  if (ilevel == outer_level) add_gravity_virial();
}

// rRESPA: after fix hill's innermost final kick (this fix is defined after it), once per contact step
void FixRingStress::final_integrate_respa(int ilevel, int /*iloop*/)
{
  if (ilevel == 0 && sampling) add_kinetic();
}

void FixRingStress::end_of_step()
{
  if (!use_respa && sampling) add_kinetic();
  const bigint step = update->ntimestep;
  if (step % interval == 0 || step == update->laststep) finish_interval();
  request_virial_next_step();
}

void FixRingStress::finish_interval()
{
  double local[27], total[27];
  for (int k = 0; k < 9; k++) {
    local[k] = kinetic_sum[k];
    local[9 + k] = fused_sum ? fused_sum[k] : contact_sum[k];
    local[18 + k] = gravity_pair_sum[k];
  }
  MPI_Allreduce(local, total, 27, MPI_DOUBLE, MPI_SUM, world);
  if (fused_sum && fused_sum[9] != contact_steps)
    error->warning(FLERR, "Fix ring/stress: pair ring/contact was sampled {} times in {} sampled contact steps",
                   fused_sum[9], contact_steps);
  const double per_contact_step = contact_steps > 0.0 ? 1.0 / contact_steps : NAN;
  const double per_gravity_step = gravity_steps > 0.0 ? 1.0 / gravity_steps : NAN;
  for (int k = 0; k < 9; k++) {
    means[k] = total[k] * per_contact_step;
    means[9 + k] = contact_styles.empty() ? 0.0 : total[9 + k] * per_contact_step;
    means[18 + k] = gravity_style.empty() ? 0.0 : (total[18 + k] + kspace_sum[k]) * per_gravity_step;
  }
  means[27] = contact_steps;
  means[28] = gravity_steps;
  reset_sums();
}

double FixRingStress::compute_vector(int n)
{
  return (n >= 0 && n < NVALUES) ? means[n] : NAN;
}
