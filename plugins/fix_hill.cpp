/* fix hill: Hill's equations with an exact epicyclic drift; see fix_hill.h for the equations, units and syntax. */

#include "fix_hill.h"
#include "respa_keyword.h"
#include "ringlmp_physics.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "kspace.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "timer.h"
#include "update.h"

#include <cmath>
#include <algorithm>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double MOMENT_OF_INERTIA_FACTOR = 0.4;    // I = 2/5 m r^2, solid sphere
static constexpr double FOUR_PI = 12.566370614359172;
static constexpr double REBUILD_SPEED_MARGIN = 2.0;    // peculiar speeds may grow in collisions before the next check
static constexpr double SKIN_STOP_MARGIN = 1.25;       // growth of the fastest peculiar speed within the coming step
static constexpr double SKIN_CHOICE_MARGIN = 1.6;      // growth an advised skin allows before a run ends for a larger one

// |v - v_flow|^2 of one atom, m^2 s^-2: the flow is v_X = 1.5 Omega Y (shear_rate = 1.5 Omega)
static inline double peculiar_speed_sq(const double *x, const double *v, double shear_rate)
{
  const double vx = v[0] - shear_rate * x[1];
  return vx * vx + v[1] * v[1] + v[2] * v[2];
}

FixHill::FixHill(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), omega_orbit(0.0), background(false), gravity_constant(0.0), use_respa(false),
    inner_calls(0), tilt_rate(0.0), tilt_ahead(0.0), tilt_set(0.0), flow_reneighbor(false), time_since_build(0.0), deform_fix(nullptr), background_pending(false),
    skin_floor(0.0), skin_cap(0.0), ended_run(false), early_ends(0), kick_factors_nlocal(-1)
{
  if (narg < 4) error->all(FLERR, "Illegal fix hill command: expected 'fix ID group hill Omega [keywords]'");
  omega_orbit = utils::numeric(FLERR, arg[3], false, lmp);
  if (!(omega_orbit > 0.0)) error->all(FLERR, "Fix hill: Omega must be > 0, got {}", arg[3]);

  int iarg = 4;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "background") == 0) {
      if (iarg + 2 > narg) error->all(FLERR, "Fix hill: keyword background needs a value G");
      gravity_constant = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(gravity_constant > 0.0)) error->all(FLERR, "Fix hill: background G must be > 0, got {}", arg[iarg + 1]);
      background = true;
      iarg += 2;
    } else if (strcmp(arg[iarg], "respa") == 0) {
      auto is_keyword = [](const char *word) {
        return strcmp(word, "background") == 0 || strcmp(word, "reneighbor") == 0 || strcmp(word, "skin") == 0;
      };
      iarg = ringlmp::read_respa_loop(lmp, "Fix hill", narg, arg, iarg + 1, is_keyword, respa_loop);
    } else if (strcmp(arg[iarg], "reneighbor") == 0) {
      if (iarg + 2 > narg || strcmp(arg[iarg + 1], "flow") != 0)
        error->all(FLERR, "Fix hill: keyword reneighbor takes the value 'flow'");
      flow_reneighbor = true;
      iarg += 2;
    } else if (strcmp(arg[iarg], "skin") == 0) {
      if (iarg + 3 > narg) error->all(FLERR, "Fix hill: keyword skin needs FLOOR CAP (m)");
      skin_floor = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      skin_cap = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(skin_floor > 0.0) || !(skin_cap >= skin_floor))
        error->all(FLERR, "Fix hill: skin needs 0 < FLOOR <= CAP, got {} {}", arg[iarg + 1], arg[iarg + 2]);
      iarg += 3;
    } else {
      error->all(FLERR, "Fix hill: unknown keyword {} (allowed: background, respa, reneighbor, skin)", arg[iarg]);
    }
  }
  if (skin_cap > 0.0 && !flow_reneighbor) error->all(FLERR, "Fix hill: keyword skin needs reneighbor flow");
  time_integrate = 1;
  vector_flag = 1;
  size_vector = 3;
  global_freq = 1;
  extvector = 0;
  if (flow_reneighbor) {
    force_reneighbor = 1;
    next_reneighbor = -1;
  }
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Fix hill requires atom_style sphere (radius, rmass, omega, torque)");
}

int FixHill::setmask()
{
  int mask = INITIAL_INTEGRATE | FINAL_INTEGRATE | INITIAL_INTEGRATE_RESPA | FINAL_INTEGRATE_RESPA | PRE_EXCHANGE |
      END_OF_STEP;
  if (background) mask |= POST_FORCE | POST_FORCE_RESPA;
  mask |= POST_INTEGRATE | POST_INTEGRATE_RESPA | PRE_FORCE_RESPA | POST_NEIGHBOR;
  return mask;
}

void FixHill::init()
{
  use_respa = ringlmp::uses_respa(lmp, "Fix hill", respa_loop);
  set_level_steps();
  if (flow_reneighbor && !neighbor->build_once)
    error->all(FLERR, "Fix hill reneighbor flow decides the neighbor rebuilds itself: use 'neigh_modify once yes'");
  if (flow_reneighbor && !domain->triclinic)
    error->all(FLERR, "Fix hill reneighbor flow needs the triclinic (sheared) box");
  tilt_rate = domain->triclinic ? RingLMP::SHEAR_RATE * omega_orbit * domain->yprd : 0.0;
  const auto deform_fixes = modify->get_fix_by_style("^deform");
  deform_fix = deform_fixes.empty() ? nullptr : deform_fixes.front();    // owns the flips, if any
  tilt_ahead = 0.0;
  tilt_set = domain->xy;
}

void FixHill::set_level_steps()
{
  // level_step[k]: timestep of respa level k+1; the outermost level runs with update->dt
  level_step.assign(respa_loop.size() + 1, update->dt);
  for (int k = (int) respa_loop.size() - 1; k >= 0; k--) level_step[k] = level_step[k + 1] / respa_loop[k];
}

void FixHill::reset_dt()
{
  set_level_steps();
  kick_factors_nlocal = -1;
}

void FixHill::setup(int vflag)
{
  // Under rRESPA the first outer half-kick takes the outer forces from FixRespa's per-level copy, made before
  // this call: the background term is added to them at that kick instead (initial_integrate_respa).
  if (background) {
    if (use_respa) background_pending = true;
    else post_force(vflag);
  }
  inner_calls = 0;
  end_run_if_skin_short();
}

// Advance the box with the particles' clock (see fix_hill.h): xy += 1.5 Omega L_Y dt, and the X edges move with
// the flow at Y = ylo, 1.5 Omega ylo, so that the whole box comoves with the shear flow.
void FixHill::advance_tilt(double dt)
{
  time_since_build += dt;
  if (tilt_rate == 0.0) return;
  const double edge_shift = RingLMP::SHEAR_RATE * omega_orbit * domain->boxlo[1] * dt;
  domain->boxlo[0] += edge_shift;
  domain->boxhi[0] += edge_shift;
  domain->xy += tilt_rate * dt;
  tilt_ahead += tilt_rate * dt;
  tilt_set = domain->xy;
  domain->set_global_box();
  domain->set_local_box();
}

// fix deform flips the box in its pre_exchange to the tilt it computed at the end of the last step; re-apply the
// increments made since then. A flip changes the triclinic basis, so under Verlet kspace must rebuild its Green's
// function now, not at fix deform's next end_of_step (else the first force after a flip comes from the old basis);
// under rRESPA pre_force_respa does it before every outer force anyway.
void FixHill::pre_exchange()
{
  if (tilt_rate == 0.0 || domain->xy == tilt_set) return;
  domain->xy += tilt_ahead;
  tilt_set = domain->xy;
  domain->set_global_box();
  domain->set_local_box();
  if (force->kspace && !use_respa) force->kspace->setup();
}

// Reference positions of a fresh neighbor list, in box (lamda) coordinates, which the comoving box keeps fixed
// for particles that follow the shear flow.
void FixHill::post_neighbor()
{
  refresh_kick_factors();
  if (!flow_reneighbor) return;
  double **x = atom->x;
  const int nlocal = atom->nlocal;
  lamda_at_build.resize(3 * (size_t) nlocal);
  for (int i = 0; i < nlocal; i++) domain->x2lamda(x[i], &lamda_at_build[3 * (size_t) i]);
  time_since_build = 0.0;
}

void FixHill::setup_post_neighbor()
{
  post_neighbor();
}

// Called after the positions of a (outer) step are updated and before Neighbor::decide(): the wrap before a box
// flip, then the shear-aware rebuild criterion (see fix_hill.h). With d the largest displacement off the flow, v the
// largest peculiar speed and t the time since the build, the pair bound one (outer) step dt ahead is
//   2 (d + REBUILD_SPEED_MARGIN v dt) + 1.5 Omega cutneighmax (t + dt);
// the lists are rebuilt now if it exceeds the skin.
void FixHill::post_integrate()
{
  if (deform_fix && deform_fix->next_reneighbor == update->ntimestep) wrap_before_flip();
  if (!flow_reneighbor) return;
  double **x = atom->x, **v = atom->v;
  const double *h = domain->h, *lo = domain->boxlo;
  const int nlocal = atom->nlocal;
  const double shear_rate = RingLMP::SHEAR_RATE * omega_orbit;
  // max |d|^2 (displacement off the flow since the build), max |v - v_flow|^2; infinite if atoms were added or
  // removed between runs (the build positions no longer match), which forces a rebuild on every rank
  double local[2] = {0.0, 0.0};
  if (lamda_at_build.size() != 3 * (size_t) nlocal) {
    local[0] = INFINITY;
  } else {
    for (int i = 0; i < nlocal; i++) {
      const double *held = &lamda_at_build[3 * (size_t) i];    // where the flow has carried the build position
      const double dx = x[i][0] - (lo[0] + h[0] * held[0] + h[5] * held[1] + h[4] * held[2]);
      const double dy = x[i][1] - (lo[1] + h[1] * held[1] + h[3] * held[2]);
      const double dz = x[i][2] - (lo[2] + h[2] * held[2]);
      local[0] = std::max(local[0], dx * dx + dy * dy + dz * dz);
      local[1] = std::max(local[1], peculiar_speed_sq(x[i], v[i], shear_rate));
    }
  }
  double global[2];
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MAX, world);
  const double dt = update->dt;
  const double bound = 2.0 * (std::sqrt(global[0]) + REBUILD_SPEED_MARGIN * std::sqrt(global[1]) * dt) +
      shear_rate * neighbor->cutneighmax * (time_since_build + dt);
  if (bound > neighbor->skin) next_reneighbor = update->ntimestep;
}

void FixHill::post_integrate_respa(int ilevel, int /*iloop*/)
{
  if (ilevel == (int) level_step.size() - 1) post_integrate();
}

// fix deform has just set the box for the end of this step: the lattice and the particles agree again.
void FixHill::end_of_step()
{
  tilt_ahead = 0.0;
  tilt_set = domain->xy;
  if (use_respa && output->restart_flag && output->next_restart == update->ntimestep) wrap_for_restart();
  end_run_if_skin_short();
}

// A restart file is written after this step (Output::write follows end_of_step). Under rRESPA the lists, and the
// wrap into the box, come at the start of a step, so an atom that crossed the radial boundary within the step lies
// outside the box; read_restart maps it back without remap v's velocity change, an error of 1.5 Omega L_Y in its
// velocity (a resumed 2 x 2 lambda_c patch had one such particle at 0.075 m/s off the flow). Wrap the atoms now,
// with that change (domain->pbc()), and rebuild the lists at the next step, which also sends them to their ranks.
void FixHill::wrap_for_restart()
{
  wrap_before_flip();
  next_reneighbor = update->ntimestep + 1;
}

// ---- the skin that follows the layer (see fix_hill.h) ------------------------------------------------------------
// Largest |v - v_flow| of all atoms, m/s (collective).
double FixHill::fastest_peculiar_speed()
{
  double **x = atom->x, **v = atom->v;
  const int nlocal = atom->nlocal;
  const double shear_rate = RingLMP::SHEAR_RATE * omega_orbit;
  double local = 0.0;
  for (int i = 0; i < nlocal; i++) local = std::max(local, peculiar_speed_sq(x[i], v[i], shear_rate));
  double global = 0.0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, world);
  return std::sqrt(global);
}

// How far the flow shears a listed pair apart in one step with this skin, m: 1.5 Omega (force cutoff + skin) dt (the
// force cutoff is 0 before LAMMPS first sets the lists up; the check at the run's setup then sees it).
double FixHill::step_shear_reach(double skin)
{
  const double force_cut = std::max(0.0, neighbor->cutneighmax - neighbor->skin);
  return RingLMP::SHEAR_RATE * omega_orbit * (force_cut + skin) * update->dt;
}

// The largest skin the fix may advise, m: CAP, or the run's own (fixed) skin.
double FixHill::largest_skin() const
{
  return skin_cap > 0.0 ? skin_cap : neighbor->skin;
}

// The skin, m, for which 2 SKIN_CHOICE_MARGIN v dt + the flow's shear reach fits, within [floor, cap].
double FixHill::advised_skin(double speed)
{
  const double floor = skin_cap > 0.0 ? skin_floor : neighbor->skin, cap = largest_skin();
  const double per_skin = step_shear_reach(1.0) - step_shear_reach(0.0);    // the reach grows with the skin
  if (per_skin >= 1.0) return cap;
  const double skin = (2.0 * SKIN_CHOICE_MARGIN * speed * update->dt + step_shear_reach(0.0)) / (1.0 - per_skin);
  return std::min(cap, std::max(floor, skin));
}

// Before a step: when a particle at SKIN_STOP_MARGIN x the fastest peculiar speed could outrun the skin within it,
// end the run here (timeout) for a larger skin, or stop LAMMPS with an error if the skin is at its cap.
void FixHill::end_run_if_skin_short()
{
  if (!flow_reneighbor) return;
  const double speed = fastest_peculiar_speed();
  const double skin = neighbor->skin, dt = update->dt;
  const double needed = 2.0 * SKIN_STOP_MARGIN * speed * dt + step_shear_reach(skin);
  if (needed <= skin) return;
  const double cap = largest_skin();
  if (skin >= cap)
    error->all(FLERR, "Fix hill: a particle moving {:.3g} m/s off the shear flow could outrun the neighbor skin "
               "({:.3g} m, the largest allowed) within one step of {:.4g} s at step {}: it needs {:.3g} m; allow a "
               "larger skin or take a shorter step", speed, skin, dt, update->ntimestep, needed);
  if (comm->me == 0)
    utils::logmesg(lmp, "fix hill: a particle moving {:.3g} m/s off the shear flow needs a neighbor skin of {:.3g} m "
                   "(now {:.3g} m): the run ends at step {} for a larger one ({:.4g} m advised)\n", speed, needed,
                   skin, update->ntimestep, advised_skin(speed));
  early_ends++;
  ended_run = true;
  timer->force_timeout();
}

void FixHill::post_run()
{
  if (ended_run) timer->reset_timeout();    // only this run ends early: the next one goes on
  ended_run = false;
}

double FixHill::compute_vector(int n)
{
  if (n == 0) return fastest_peculiar_speed();
  if (n == 1) return advised_skin(fastest_peculiar_speed());
  return early_ends;
}

// fix deform flips the box in this step's pre_exchange (it set next_reneighbor for it). Its flip remaps atoms that
// lie outside the box onto the flipped lattice without the velocity change of remap v, so an atom that has crossed
// the radial boundary since the last rebuild would keep the shear velocity of the image it left (an error of
// 1.5 Omega L_Y). Wrap the atoms first with LAMMPS's own pbc(), which applies remap v; the rebuild follows.
void FixHill::wrap_before_flip()
{
  domain->x2lamda(atom->nlocal);
  domain->pbc();
  domain->lamda2x(atom->nlocal);
}

// kick_factors for the local atoms: level_step[k]/2 * ftm2v divided by m and by 2/5 m r^2 (the divisions kick()
// would make, so the kicks are the same to the bit)
void FixHill::refresh_kick_factors()
{
  const double *rmass = atom->rmass, *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const size_t levels = level_step.size();
  kick_factors.resize(2 * levels * (size_t) nlocal);
  for (size_t k = 0; k < levels; k++) {
    const double dtf = 0.5 * level_step[k] * force->ftm2v;
    double *factor = &kick_factors[2 * k * (size_t) nlocal];
    for (int i = 0; i < nlocal; i++) {
      factor[2 * i] = dtf / rmass[i];
      factor[2 * i + 1] = dtf / (MOMENT_OF_INERTIA_FACTOR * rmass[i] * radius[i] * radius[i]);
    }
  }
  kick_factors_nlocal = nlocal;
}

// the kick factors of respa level `level` for the local atoms (refreshed if the atom count changed)
const double *FixHill::level_factors(int level)
{
  if (kick_factors_nlocal != atom->nlocal) refresh_kick_factors();
  return &kick_factors[2 * (size_t) level * (size_t) atom->nlocal];
}

// v += dt_level/2 * f/m and omega += dt_level/2 * torque / I for atom i, with its factors (dtfm, dtirot)
static inline void kick_atom(int i, const double *factor, double **v, double **f, double **omega, double **torque)
{
  const double dtfm = factor[2 * i], dtirot = factor[2 * i + 1];
  v[i][0] += dtfm * f[i][0];
  v[i][1] += dtfm * f[i][1];
  v[i][2] += dtfm * f[i][2];
  omega[i][0] += dtirot * torque[i][0];
  omega[i][1] += dtirot * torque[i][1];
  omega[i][2] += dtirot * torque[i][2];
}

// the half kick of respa level `level` for the atoms of the group
void FixHill::kick(int level)
{
  const double *factor = level_factors(level);
  double **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit) kick_atom(i, factor, v, f, omega, torque);
}

// The innermost level's half kick followed by the exact solution of the force-free Hill equations over dt, in one
// pass over the atoms. The flow, written in Hill coordinates x = -Y, y = X:
//   A = v_y + 2 Omega x (conserved),  x_c = 2A/Omega (guiding centre),  guiding-centre drift dy/dt = -3A.
void FixHill::kick_and_flow(double dt)
{
  const double *factor = level_factors(0);
  double **x = atom->x, **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double w = omega_orbit;
  const double c = cos(w * dt), s = sin(w * dt);
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    kick_atom(i, factor, v, f, omega, torque);
    const double v0 = v[i][0], v1 = v[i][1], v2 = v[i][2];
    const double xh = -x[i][1], yh = x[i][0];
    const double vxh = -v1, vyh = v0;
    const double a_const = vyh + 2.0 * w * xh;
    const double x_centre = 2.0 * a_const / w;
    const double dx0 = xh - x_centre;
    const double xh_new = x_centre + dx0 * c + (vxh / w) * s;
    const double vxh_new = -w * dx0 * s + vxh * c;
    const double yh_new = yh - 3.0 * a_const * dt - 2.0 * (dx0 * s + (vxh / w) * (1.0 - c));
    const double vyh_new = a_const - 2.0 * w * xh_new;
    x[i][0] = yh_new;
    x[i][1] = -xh_new;
    v[i][0] = vyh_new;
    v[i][1] = -vxh_new;
    const double z = x[i][2];
    x[i][2] = z * c + (v2 / w) * s;
    v[i][2] = -w * z * s + v2 * c;
  }
}

void FixHill::initial_integrate(int /*vflag*/)
{
  kick_and_flow(update->dt);
  advance_tilt(update->dt);
}

void FixHill::final_integrate()
{
  kick(0);
}

void FixHill::initial_integrate_respa(int vflag, int ilevel, int /*iloop*/)
{
  const int outermost = (int) level_step.size() - 1;
  if (ilevel > outermost) error->all(FLERR, "Fix hill: run_style respa has more levels than its respa keyword");
  if (ilevel == outermost) {
    long expected = 1;
    for (int factor : respa_loop) expected *= factor;
    if (inner_calls != 0 && inner_calls != expected)
      error->all(FLERR, "Fix hill: {} innermost steps per outer step, but the respa keyword implies {}",
                 inner_calls, expected);
    inner_calls = 0;
    if (background_pending) {
      post_force(vflag);
      background_pending = false;
    }
  }
  if (ilevel == 0) {
    kick_and_flow(level_step[0]);
    advance_tilt(level_step[0]);
    inner_calls++;
  } else {
    kick(ilevel);
  }
}

void FixHill::final_integrate_respa(int ilevel, int /*iloop*/)
{
  kick(ilevel);
}

// Cancel the neutralising background's vertical field: PPPM in a z-periodic box adds +4 pi G rho_mean (Z - Z_cm)
// to the vertical acceleration of a thin sheet; subtract it.
void FixHill::post_force(int /*vflag*/)
{
  double **x = atom->x, **f = atom->f;
  double *rmass = atom->rmass;
  const int nlocal = atom->nlocal;
  double local[2] = {0.0, 0.0};    // sum m, sum m z over all atoms (the background is the whole system's)
  for (int i = 0; i < nlocal; i++) {
    local[0] += rmass[i];
    local[1] += rmass[i] * x[i][2];
  }
  double total[2];
  MPI_Allreduce(local, total, 2, MPI_DOUBLE, MPI_SUM, world);
  if (total[0] <= 0.0) return;
  const double z_cm = total[1] / total[0];
  const double coeff = FOUR_PI * gravity_constant * total[0] / (domain->xprd * domain->yprd * domain->zprd);
  int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    f[i][2] -= coeff * rmass[i] * (x[i][2] - z_cm) / force->ftm2v;
  }
}

// PPPM's k vectors and Green's function follow the tilt only when kspace->setup() runs (fix deform: at the end of
// each outer step); the tilt has moved on during the inner steps, so set kspace up for the current box before the
// outer forces.
void FixHill::pre_force_respa(int /*vflag*/, int ilevel, int /*iloop*/)
{
  if (ilevel == (int) level_step.size() - 1 && force->kspace && tilt_rate != 0.0) force->kspace->setup();
}

void FixHill::post_force_respa(int vflag, int ilevel, int /*iloop*/)
{
  if (ilevel == (int) level_step.size() - 1) post_force(vflag);
}
