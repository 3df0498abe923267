/* fix ring/stress: interval means of the three parts of the momentum-flux (pressure) tensor of a ring patch.
 *
 * All sums are 3x3 tensors in LAMMPS axes (X = y_hill, Y = -x_hill, Z = z), row a, column b, SI units (J = N m);
 * divided by the patch area L_X L_Y they are the vertically integrated pressure tensor (kg s^-2), and
 * nu = P_xy(Hill) / (1.5 Omega Sigma) with P_xy(Hill) = -P_YX(LAMMPS) (ringlmp.viscosity does the rest).
 *   translational  K_ab = sum_i m_i v'_a v'_b, v' = v - (1.5 Omega Y, 0, 0) the velocity off the shear flow,
 *                  after the (innermost) final kick of every contact step;
 *   collisional    C_ab = sum over contacts of dx_a F_b, dx = x_i - x_j, F the contact force on i (normal,
 *                  tangential and cohesive), every contact step (or every J-th, contact_every J, as K): from
 *                  pair ring/contact's own accumulator
 *                  (all 9 components), or from the LAMMPS virial of the contact sub-styles (granular,
 *                  cohesion/bridge; 6 components, so C_YX = C_XY = sum dX F_Y);
 *   gravitational  W_ab = the virial of the gravity sub-style (coul/long with dielectric -1: its virial is the
 *                  gravitational one, sign included) plus the kspace virial, at every gravity evaluation (every
 *                  outer rRESPA step, the only steps where gravity is computed), or at every K-th of them
 *                  (gravity_every K) and the last of each interval: the patch-wide gravity virial changes on the
 *                  orbital time scale, and tallying it costs a per-pair virial in coul/long on every sampled step.
 * Each is averaged over the steps of the output interval it sampled (contact steps for K and C, gravity steps for
 * W). An
 * interval ends at every multiple of N LAMMPS steps and at the last step of every run command; at its end the sums
 * are reduced over the MPI ranks and the means stored in the global vector (no communication when it is read).
 * A run that ends before its last step (fix hill ends one for a larger neighbour skin) leaves its interval open:
 * the next run goes on summing into it. Setup force calls (which repeat the last step's forces) are not counted. The fix changes no force or velocity;
 * for the LAMMPS virials it asks for the global virial on the steps it samples (through its own compute pressure).
 *
 * Global vector (29 values): 0-8 K, 9-17 C, 18-26 W (each row-major XX XY XZ YX ... ZZ), 27 contact steps and
 * 28 gravity steps in the interval; NaN means where the interval had no step (or the part is not present).
 *
 * Syntax: fix ID group ring/stress Omega N [contact style ...] [gravity style] [gravity_every K] [contact_every J]
 *         [respa n1 ...]
 *   Omega : orbital frequency, s^-1 (the shear flow 1.5 Omega Y)
 *   N     : output interval, LAMMPS steps
 *   contact ring/contact      : the fused pair style's own accumulator (exact C_ab, all 9 components)
 *   contact granular [other]  : the LAMMPS virial of these pair (sub-)styles
 *   gravity coul/long         : the gravity pair sub-style (with kspace, if defined)
 *   gravity_every K           : sample the gravity virial every K LAMMPS steps (default 1; K > 1 only with
 *                               contact ring/contact, whose accumulator needs no LAMMPS virial)
 *   contact_every J           : sample K and C on the contact steps k = 0, J, 2J, ... of the LAMMPS clock (k the
 *                               contact step's index from step 0: a resumed run samples as an uninterrupted one)
 *                               (default 1; J > 1 only with contact ring/contact). A contact lasts ~30 contact
 *                               steps (the "auto" timestep), so every J-th still samples each one several times;
 *                               the trajectory is the same, summing dx_a F_b over the contacts costs ~10 % of a
 *                               clumped run when done on every step
 *   respa n1 ...              : the loop factors of run_style respa (contacts on level 1, gravity on the outermost)
 */
#ifndef RINGLMP_FIX_RING_STRESS_H
#define RINGLMP_FIX_RING_STRESS_H

#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixRingStress : public Fix {
 public:
  FixRingStress(class LAMMPS *, int, char **);
  ~FixRingStress() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void post_force(int) override;
  void post_force_respa(int, int, int) override;
  void final_integrate_respa(int, int) override;
  void post_integrate() override;
  void post_integrate_respa(int, int) override;
  void end_of_step() override;
  void post_run() override;
  double compute_vector(int) override;

  static constexpr int NVALUES = 29;

 private:
  double omega_orbit;                       // s^-1
  int interval;                             // N, LAMMPS steps
  std::vector<std::string> contact_styles;  // pair (sub-)styles of the contacts
  std::string gravity_style;                // pair sub-style of gravity ("" = none)
  std::vector<int> respa_loop;
  int outer_level;                          // respa level of gravity (0 under Verlet)
  int gravity_every;                        // sample the gravity virial every this many LAMMPS steps
  int contact_every;                        // sample K and C every this many contact steps
  bigint contact_steps_per_step;            // contact (innermost) steps per LAMMPS step
  bigint counted_step;                      // the LAMMPS step whose contact steps inner_count counts
  int inner_count;                          // contact steps started in that LAMMPS step
  bool sampling;                            // the current contact step is sampled
  bool interval_open;                       // the last run ended before its last step, inside an interval
  int *pair_sample;                         // pair ring/contact's flag: accumulate on this contact step
  bool use_respa;
  bool fused_contact;                       // contacts from pair ring/contact's accumulator

  std::vector<class Pair *> contact_pairs;  // LAMMPS-virial contact styles (not fused)
  class Pair *gravity_pair;
  double *fused_sum;                        // pair ring/contact's accumulator (9 sums + sampled calls)
  class Compute *virial_request;            // compute pressure whose steps make LAMMPS tally the virial
  std::string virial_request_id;

  double kinetic_sum[9], contact_sum[9], gravity_pair_sum[9], kspace_sum[9];
  double contact_steps, gravity_steps;
  double means[NVALUES];

  void add_kinetic();
  void start_contact_step();
  void add_contact_virial();
  void add_gravity_virial();
  void finish_interval();
  void reset_sums();
  void request_virial_next_step();
};

}    // namespace LAMMPS_NS

#endif
