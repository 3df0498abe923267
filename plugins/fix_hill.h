/* fix hill: Hill's equations of the local shearing sheet, integrated with an exact epicyclic drift.
 *
 * Frame (LAMMPS axes): X = orbital direction (y_hill), Y = -radial (-x_hill), Z = vertical. In these axes
 *   d2X/dt2 = F_X + 2 Omega dY/dt
 *   d2Y/dt2 = F_Y + 3 Omega^2 Y - 2 Omega dX/dt
 *   d2Z/dt2 = F_Z - Omega^2 Z
 * with F the force per unit mass from pair styles and kspace (m s^-2), Omega in s^-1, units si.
 *
 * Scheme: kick(dt/2) - exact Hill flow(dt) - kick(dt/2). Without forces the flow is the analytic epicycle, so
 * free epicycles and their guiding-centre drift are exact to round-off over any number of orbits; the scheme is
 * time-symmetric (the SEI idea of Rein & Tremaine 2011). Spins: omega += dt/2 * torque / (2/5 m r^2) per half kick,
 * as nve/sphere. Under run_style respa each level kicks with its own step and the flow runs on level 1 (innermost).
 *
 * Shear clock: in a triclinic box the fix also advances the tilt xy by 1.5 Omega L_Y dt each time it advances the
 * positions (every innermost step), so remaps and ghost images always use the lattice of the particles' time.
 * fix deform (defined before this fix, `xy vel 1.5*Omega*L_Y remap v flip yes`) still owns the box: it resets xy to
 * the same value at the end of each (outer) step and performs the flips; after a flip this fix re-applies the
 * increments fix deform has not yet counted.
 *
 * Flips: fix deform flips the box at the start of the step after the tilt passes L_X / 2, remapping atoms that lie
 * outside the box without remap v's velocity change; this fix therefore wraps the atoms itself (domain->pbc(),
 * velocities included) in post_integrate of the flip step, before fix deform's pre_exchange. Under rRESPA the fix
 * also sets kspace up for the current tilt before the outer forces (fix deform does so only at the end of the
 * outer step, one outer step of shear late).
 *
 * Comoving box: the X edges move with the flow at Y = ylo (1.5 Omega ylo) while the tilt grows, so every point of
 * the box moves with the shear flow v_X = 1.5 Omega Y and a particle on the flow keeps its box (lamda)
 * coordinates; PPPM's grid, the bins and the MPI subdomains then comove with the flow. The box drifts along X by
 * L_X / 2 per flip (2.4e5 m after 100 orbits of a 500 m patch: 2e-11 m of double precision); it is not moved back,
 * because moving it by a period makes atoms just outside it wrap to beyond the other side, where an MPI exchange
 * drops them.
 *
 * Shear-aware rebuilds (keyword reneighbor flow, with `neigh_modify once yes`): LAMMPS's own check counts the
 * absolute motion of atoms and box corners, which in a shearing box is the flow itself (1.5 Omega L_Y / 2 at the
 * radial edges) and forces a rebuild every ~skin / (Omega L_Y) whatever the particles do. A pair's separation
 * changes only by the particles' displacements off the flow, d_i = h (lamda_i - lamda_i,build), and by the
 * flow's shear across the pair, 1.5 Omega |Y_ij| t with |Y_ij| <= cutneighmax for any pair that can come within the
 * force cutoff. The fix forces a rebuild before 2 max|d| + 1.5 Omega cutneighmax t can reach the skin, looking
 * ahead with 2x the largest peculiar speed |v - v_flow|, evaluated every (outer) step. Rebuild intervals then
 * depend on the velocity dispersion, not on the patch size.
 *
 * Skin that follows the layer (keyword skin FLOOR CAP, with reneighbor flow): the lists are built at the start of a
 * (outer) step at the earliest, so even a rebuild at every step lets a particle move v dt off the flow on old lists;
 * PPPM needs it within half the skin of its subdomain, and a pair closing at 2v may not close the skin:
 *   2 v dt + 1.5 Omega cutneighmax dt <= skin.
 * At the end of every step the fix checks the coming one with the peculiar speeds grown by SKIN_STOP_MARGIN; when it
 * fails, the fix ends the run there (timer timeout, reset at the end of the run: the state is whole, the next run
 * goes on), so that the deck or driver can raise the skin and continue; at the cap it stops LAMMPS with an error
 * instead, before any pair is missed. The run's next skin is f_ID[2]: the skin that holds for speeds grown by
 * SKIN_CHOICE_MARGIN, within [FLOOR, CAP] (FLOOR = CAP: a fixed skin, still checked).
 * Restart files: under rRESPA an atom may lie outside the box at the end of a step (the wrap comes with the
 * lists, at a step's start), and read_restart maps it back without remap v's velocity change; at a step that writes
 * one, the fix wraps the atoms itself (pbc with remap v) and has the lists rebuilt at the next step.
 * Global vector: [1] the largest peculiar speed |v - v_flow| now, m/s; [2] the skin for the next run, m; [3] runs
 * ended early for a larger skin so far.
 *
 * Syntax: fix ID group hill Omega [background G] [respa n1 n2 ...] [reneighbor flow [skin FLOOR CAP]]
 *   background G : add f_Z,i += -(4 pi G m_i M_tot / V)(Z_i - Z_cm), G in m^3 kg^-1 s^-2; cancels the vertical
 *                  field of the neutralising background PPPM adds in a z-periodic box (applied on the outermost
 *                  respa level, where kspace runs)
 *   respa n1 ... : the loop factors given to run_style respa (needed for the per-level steps; checked at run time)
 *   reneighbor flow : the fix decides neighbor rebuilds from motion off the shear flow (needs neigh_modify once yes)
 *   skin FLOOR CAP : the neighbor skins (m) the fix may advise, FLOOR <= CAP (default: the skin of the run, fixed)
 */
#ifndef RINGLMP_FIX_HILL_H
#define RINGLMP_FIX_HILL_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

class FixHill : public Fix {
 public:
  FixHill(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  void pre_exchange() override;
  void end_of_step() override;
  void initial_integrate_respa(int, int, int) override;
  void post_force_respa(int, int, int) override;
  void pre_force_respa(int, int, int) override;
  void final_integrate_respa(int, int) override;
  void reset_dt() override;
  void post_integrate() override;
  void post_integrate_respa(int, int) override;
  void post_neighbor() override;
  void setup_post_neighbor() override;
  void post_run() override;
  double compute_vector(int) override;

 private:
  double omega_orbit;              // s^-1
  bool background;                 // apply the uniform-background vertical correction
  double gravity_constant;         // m^3 kg^-1 s^-2
  std::vector<int> respa_loop;     // loop factors n1, n2, ... of run_style respa
  std::vector<double> level_step;  // timestep of each respa level, s
  bool use_respa;
  long inner_calls;                // level-1 flows since the last outermost kick (consistency check)

  double tilt_rate;                // d(xy)/dt = 1.5 Omega L_Y, m s^-1 (0 for an orthogonal box)
  double tilt_ahead;               // tilt added since fix deform last set the box, m
  double tilt_set;                 // xy as this fix last set it, m

  bool flow_reneighbor;                 // this fix decides neighbor rebuilds (keyword reneighbor flow)
  std::vector<double> lamda_at_build;   // box coordinates of the local atoms at the last neighbor build
  double time_since_build;              // s
  class Fix *deform_fix;                // the fix deform that owns the box (flips)
  bool background_pending;              // rRESPA: add the background term at the first outer kick after setup
  double skin_floor, skin_cap;          // skins the fix may advise, m (0: the run's own skin, fixed)
  bool ended_run;                       // this fix forced the timeout that ends the current run
  int early_ends;                       // runs ended early for a larger skin

  // per atom and respa level: dt_level/2 * ftm2v / m and the same over I = 2/5 m r^2 (1 / (kg m^2)), as kick()
  // would divide them out; atoms are reordered and exchanged only when the lists are rebuilt, so the factors are
  // refreshed there (post_neighbor) and whenever the timestep or the local atom count changes
  std::vector<double> kick_factors;
  int kick_factors_nlocal;

  void refresh_kick_factors();
  const double *level_factors(int level);
  void kick(int level);
  void kick_and_flow(double dt);
  void advance_tilt(double dt);
  void wrap_before_flip();
  void wrap_for_restart();
  void set_level_steps();
  double fastest_peculiar_speed();
  double step_shear_reach(double skin);
  double largest_skin() const;
  double advised_skin(double speed);
  void end_run_if_skin_short();
};

}    // namespace LAMMPS_NS

#endif
