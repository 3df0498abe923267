/* ----------------------------------------------------------------------
   ringlmp: pair style cohesion/bridge -- see pair_cohesion_bridge.h for
   the force law F_C = c * 4 (beta R_eff)^2 and its units.
------------------------------------------------------------------------- */

#include "pair_cohesion_bridge.h"
#include "ringlmp_physics.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"

#include <cmath>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

PairCohesionBridge::PairCohesionBridge(LAMMPS *lmp) :
    Pair(lmp), strength(nullptr), shape(nullptr), max_radius(0.0)
{
  single_enable = 1;
  // coefficients are not stored in restart files: decks re-issue pair_coeff after read_restart
  restartinfo = 0;
  writedata = 0;
}

/* ---------------------------------------------------------------------- */

PairCohesionBridge::~PairCohesionBridge()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(strength);
    memory->destroy(shape);
  }
}

/* ---------------------------------------------------------------------- */

void PairCohesionBridge::allocate()
{
  allocated = 1;
  const int np1 = atom->ntypes + 1;
  memory->create(setflag, np1, np1, "pair:setflag");
  for (int i = 1; i < np1; i++)
    for (int j = i; j < np1; j++) setflag[i][j] = 0;
  memory->create(cutsq, np1, np1, "pair:cutsq");
  memory->create(strength, np1, np1, "pair:strength");
  memory->create(shape, np1, np1, "pair:shape");
}

/* ---------------------------------------------------------------------- */

void PairCohesionBridge::settings(int narg, char **arg)
{
  if (narg != 0)
    error->all(FLERR, "Illegal pair_style cohesion/bridge command: it takes no arguments, got '{}'",
               arg[0]);
}

/* ----------------------------------------------------------------------
   pair_coeff I J c beta
------------------------------------------------------------------------- */

void PairCohesionBridge::coeff(int narg, char **arg)
{
  if (narg != 4)
    error->all(FLERR, "Incorrect args for pair_coeff cohesion/bridge: expected 'I J c beta', got {} "
               "arguments", narg);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const double c_one = utils::numeric(FLERR, arg[2], false, lmp);
  const double beta_one = utils::numeric(FLERR, arg[3], false, lmp);
  if (!std::isfinite(c_one) || c_one < 0.0)
    error->all(FLERR, "pair_coeff cohesion/bridge: cohesive strength c = {} must be >= 0", arg[2]);
  if (!std::isfinite(beta_one) || beta_one <= 0.0 || beta_one > 1.0)
    error->all(FLERR, "pair_coeff cohesion/bridge: shape parameter beta = {} must be in (0, 1]", arg[3]);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      strength[i][j] = c_one;
      shape[i][j] = beta_one;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair_coeff cohesion/bridge: no type pairs set");
}

/* ---------------------------------------------------------------------- */

void PairCohesionBridge::init_style()
{
  if (!atom->radius_flag)
    error->all(FLERR, "Pair style cohesion/bridge requires atom attribute radius (atom_style sphere)");

  // contacts are found from each pair's own radii, so the list is built with per-atom sizes
  neighbor->add_request(this, NeighConst::REQ_SIZE);

  // the force cutoff is the largest possible radius sum: twice the largest radius of any atom
  double local_max = 0.0;
  const double *radius = atom->radius;
  for (int i = 0; i < atom->nlocal; i++) local_max = MAX(local_max, radius[i]);
  MPI_Allreduce(&local_max, &max_radius, 1, MPI_DOUBLE, MPI_MAX, world);
}

/* ---------------------------------------------------------------------- */

double PairCohesionBridge::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    if (setflag[i][i] == 0 || setflag[j][j] == 0)
      error->all(FLERR, "Pair cohesion/bridge coefficients for types {} {} are not set", i, j);
    strength[i][j] = sqrt(strength[i][i] * strength[j][j]);
    shape[i][j] = sqrt(shape[i][i] * shape[j][j]);
  }
  strength[j][i] = strength[i][j];
  shape[j][i] = shape[i][j];
  return 2.0 * max_radius;
}

/* ---------------------------------------------------------------------- */

void PairCohesionBridge::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **f = atom->f;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  double evdwl = 0.0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xtmp = x[i][0];
    const double ytmp = x[i][1];
    const double ztmp = x[i][2];
    const double radi = radius[i];
    const int itype = type[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radsum = radi + radius[j];
      if (rsq >= radsum * radsum || rsq == 0.0) continue;

      const int jtype = type[j];
      const double r = sqrt(rsq);
      const double reff_beta = shape[itype][jtype] * radi * radius[j] / radsum;
      const double fcohesion = RingLMP::bridge_force(strength[itype][jtype], reff_beta);
      // attraction: the force on i points from i towards j, i.e. along -del
      const double fpair = -fcohesion / r;

      f[i][0] += delx * fpair;
      f[i][1] += dely * fpair;
      f[i][2] += delz * fpair;
      if (newton_pair || j < nlocal) {
        f[j][0] -= delx * fpair;
        f[j][1] -= dely * fpair;
        f[j][2] -= delz * fpair;
      }

      if (eflag) evdwl = -fcohesion * (radsum - r);
      if (evflag) ev_tally(i, j, nlocal, newton_pair, evdwl, 0.0, fpair, delx, dely, delz);
    }
  }

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ---------------------------------------------------------------------- */

double PairCohesionBridge::single(int i, int j, int itype, int jtype, double rsq,
                                  double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  const double radi = atom->radius[i];
  const double radj = atom->radius[j];
  const double radsum = radi + radj;
  fforce = 0.0;
  if (rsq >= radsum * radsum || rsq == 0.0) return 0.0;
  const double r = sqrt(rsq);
  const double reff_beta = shape[itype][jtype] * radi * radj / radsum;
  const double fcohesion = RingLMP::bridge_force(strength[itype][jtype], reff_beta);
  fforce = -fcohesion / r;
  return -fcohesion * (radsum - r);
}

/* ---------------------------------------------------------------------- */

double PairCohesionBridge::memory_usage()
{
  const double np1 = atom->ntypes + 1;
  return Pair::memory_usage() + 2.0 * np1 * np1 * sizeof(double);
}
