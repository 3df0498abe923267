/* ----------------------------------------------------------------------
   ringlmp: pair style ring/contact -- see pair_ring_contact.h for the
   equations and units. One neighbor loop, one history array.

   The arithmetic of each contact follows pair granular's sub-models
   (gran_sub_mod_normal/damping/tangential/rolling/twisting.cpp and
   GranularModel::calculate_forces of LAMMPS 22 Jul 2025) operation by
   operation, so that without cohesion the forces are the same to the
   last bit and trajectories of both styles stay together.
------------------------------------------------------------------------- */

#include "pair_ring_contact.h"
#include "ringlmp_physics.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;

namespace {

// the wheel ships no fix_neigh_history.h: this is the start of FixNeighHistory's data layout in
// LAMMPS 22 Jul 2025 (src/fix_neigh_history.h), enough to reach the members pair styles use.
// The class derives from Fix exactly as FixNeighHistory does, so its members land at the same
// offsets. It is never instantiated; check_history_layout() verifies it against a fresh fix.
struct NeighHistoryLayout : public Fix {
  int nlocal_neigh;       // public in FixNeighHistory
  int nall_neigh;
  int use_bit_flag;
  int **firstflag;        // per neighbor: 1 if in contact
  double **firstvalue;    // per neighbor: dnum history values
  Pair *pair;             // pair style whose list the fix follows
  int newton_pair;        // protected in FixNeighHistory
  int dnum, dnumbytes;
};

const char *const HISTORY_ID = "NEIGH_HISTORY_GRANULAR";    // pair granular's ID: restart files interoperate
const char *const DUMMY_ID = "NEIGH_HISTORY_RING_CONTACT_DUMMY";
constexpr int SIZE_HISTORY = 9;    // tangential 0-2, rolling 3-5, twisting 6 (7, 8 unused), as pair granular
constexpr double EPSILON = 1e-10;      // pair granular's threshold for re-projecting a history vector
constexpr double MY_PI = 3.14159265358979323846;
constexpr int NPARAMS = 13;

inline NeighHistoryLayout *history_of(Fix *fix)
{
  return static_cast<NeighHistoryLayout *>(fix);
}

inline double dot3(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline double len3(const double *a)
{
  return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// project v onto the plane normal to the unit vector n, keeping |v| (GranSubMod::rotate_rescale_vec)
inline void rotate_rescale(double *v, const double *n)
{
  const double rsht = dot3(v, n);
  const double shrmag = len3(v);
  v[0] = v[0] - rsht * n[0];
  v[1] = v[1] - rsht * n[1];
  v[2] = v[2] - rsht * n[2];
  const double prjmag = len3(v);
  const double scale = prjmag > 0 ? shrmag / prjmag : 0;
  v[0] *= scale;
  v[1] *= scale;
  v[2] *= scale;
}

}    // namespace

/* ---------------------------------------------------------------------- */

PairRingContact::PairRingContact(LAMMPS *lmp) :
    Pair(lmp), params(nullptr), max_radius(0.0), fix_history(nullptr), freeze_group_bit(0),
    stress_tally(false)
{
  for (double &value : stress_sum) value = 0.0;
  single_enable = 0;
  no_virial_fdotr_compute = 1;    // torques: the virial is tallied per pair, as pair granular does
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;
  // coefficients are not stored in restart files: decks re-issue pair_coeff after read_restart;
  // the contact history is (fix NEIGH_HISTORY)
  restartinfo = 0;
  writedata = 0;
  beyond_contact = 0;
  nondefault_history_transfer = 0;    // as pair granular here: a partner's history is the negative

  // for compute pair (summed over ranks), tallied on energy steps: contacts, contacts sliding at
  // the tangential, rolling and twisting limits
  nextra = 4;
  pvector = new double[nextra];
  for (int k = 0; k < nextra; k++) pvector[k] = 0.0;

  // placeholder so the history fix, created at init, keeps this position in the fix list (as
  // pair granular does)
  modify->add_fix(std::string(DUMMY_ID) + " all DUMMY");
}

/* ---------------------------------------------------------------------- */

PairRingContact::~PairRingContact()
{
  if (copymode) return;
  delete[] pvector;
  if (fix_history) modify->delete_fix(HISTORY_ID);
  else if (modify->get_fix_by_id(DUMMY_ID)) modify->delete_fix(DUMMY_ID);

  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->sfree(params);
  }
}

/* ---------------------------------------------------------------------- */

void PairRingContact::allocate()
{
  allocated = 1;
  const int np1 = atom->ntypes + 1;
  memory->create(setflag, np1, np1, "pair:setflag");
  for (int i = 1; i < np1; i++)
    for (int j = i; j < np1; j++) setflag[i][j] = 0;
  memory->create(cutsq, np1, np1, "pair:cutsq");
  // one block: row pointers, then np1 x np1 Params
  const size_t rows = sizeof(Params *) * np1;
  const size_t bytes = rows + sizeof(Params) * np1 * np1;
  char *block = (char *) memory->smalloc(bytes, "pair:params");
  memset(block, 0, bytes);
  params = (Params **) block;
  auto *data = (Params *) (block + rows);
  for (int i = 0; i < np1; i++) params[i] = data + i * np1;
}

/* ---------------------------------------------------------------------- */

void PairRingContact::settings(int narg, char **arg)
{
  if (narg != 0)
    error->all(FLERR, "Illegal pair_style ring/contact command: it takes no arguments, got '{}'", arg[0]);
}

/* ----------------------------------------------------------------------
   pair_coeff I J kn e kt xt mu kr gr mur ktw gtw mutw c beta
------------------------------------------------------------------------- */

void PairRingContact::coeff(int narg, char **arg)
{
  const bool per_pair = narg == 3 + NPARAMS && strcmp(arg[2 + NPARAMS], "reff") == 0;
  if (narg != 2 + NPARAMS && !per_pair)
    error->all(FLERR, "Incorrect args for pair_coeff ring/contact: expected 'I J kn e kt xt mu kr gr mur ktw "
               "gtw mutw c beta [reff]' ({} or {} arguments), got {}", 2 + NPARAMS, 3 + NPARAMS, narg);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  static const char *const names[NPARAMS] = {
      "normal stiffness kn", "restitution e", "tangential stiffness kt", "tangential damping ratio xt",
      "sliding friction mu", "rolling stiffness kr", "rolling damping gr", "rolling friction mur",
      "twisting stiffness ktw", "twisting damping gtw", "twisting friction mutw", "cohesive strength c",
      "shape parameter beta"};
  double value[NPARAMS];
  for (int k = 0; k < NPARAMS; k++) {
    value[k] = utils::numeric(FLERR, arg[2 + k], false, lmp);
    if (!std::isfinite(value[k]) || value[k] < 0.0)
      error->all(FLERR, "pair_coeff ring/contact: {} = {} must be a finite number >= 0", names[k], arg[2 + k]);
  }
  // the Coulomb resets divide by the history springs' stiffness
  for (int k : {2, 5, 8})
    if (value[k] == 0.0)
      error->all(FLERR, "pair_coeff ring/contact: {} = {} must be > 0", names[k], arg[2 + k]);
  if (value[1] <= 0.0 || value[1] > 1.0)
    error->all(FLERR, "pair_coeff ring/contact: restitution e = {} must be in (0, 1]", arg[3]);
  if (value[12] <= 0.0 || value[12] > 1.0)
    error->all(FLERR, "pair_coeff ring/contact: shape parameter beta = {} must be in (0, 1]", arg[14]);

  Params p;
  p.kn = value[0];
  p.restitution = value[1];
  const double logcor = log(p.restitution);
  p.damp = -2 * logcor / sqrt(MY_PI * MY_PI + logcor * logcor);    // as coeff_restitution with hooke
  p.kt = value[2];
  p.xt = value[3];
  p.mu = value[4];
  p.kr = value[5];
  p.gr = value[6];
  p.mur = value[7];
  p.ktw = value[8];
  p.gtw = value[9];
  p.mutw = value[10];
  p.strength = value[11];
  p.beta = value[12];
  p.per_pair = per_pair ? 1 : 0;

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      params[i][j] = p;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair_coeff ring/contact: no type pairs set");
}

/* ---------------------------------------------------------------------- */

void PairRingContact::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag)
    error->all(FLERR, "Pair style ring/contact requires atom attributes radius, rmass, omega (atom_style sphere)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair style ring/contact requires ghost atoms store velocity (comm_modify vel yes)");
  for (const auto &ifix : modify->get_fix_list())
    if (ifix->rigid_flag) error->all(FLERR, "Pair style ring/contact does not support fix {}", ifix->style);

  neighbor->add_request(this, NeighConst::REQ_SIZE | NeighConst::REQ_HISTORY);

  // first init: the history fix replaces the placeholder; a restart file's history for this ID and
  // style is unpacked into it when it is created
  if (fix_history == nullptr) {
    if (modify->get_fix_by_id(HISTORY_ID))
      error->all(FLERR, "Pair style ring/contact: fix {} exists already (pair granular in the same run?)",
                 HISTORY_ID);
    Fix *fix = modify->replace_fix(DUMMY_ID,
                                   std::string(HISTORY_ID) + " all NEIGH_HISTORY " + std::to_string(SIZE_HISTORY), 1);
    NeighHistoryLayout *layout = history_of(fix);
    // a fresh FixNeighHistory has pair == nullptr and use_bit_flag == 1 (restart data may already have
    // been unpacked, so its per-neighbor pointers are not checked)
    if (strcmp(fix->style, "NEIGH_HISTORY") != 0 || layout->pair != nullptr || layout->use_bit_flag != 1 ||
        layout->dnum != SIZE_HISTORY || layout->dnumbytes != SIZE_HISTORY * (int) sizeof(double) ||
        layout->newton_pair != force->newton_pair)
      error->all(FLERR, "Pair style ring/contact: fix NEIGH_HISTORY of this LAMMPS build does not have the "
                 "data layout of LAMMPS 22 Jul 2025 (plugins/pair_ring_contact.cpp)");
    layout->pair = this;
    fix_history = fix;
  } else {
    fix_history = modify->get_fix_by_id(HISTORY_ID);
    if (!fix_history) error->all(FLERR, "Pair style ring/contact: could not find its fix {}", HISTORY_ID);
  }

  auto freezes = modify->get_fix_by_style("^freeze");
  if (freezes.size() > 1) error->all(FLERR, "Only one fix freeze command at a time allowed");
  freeze_group_bit = freezes.empty() ? 0 : freezes.front()->groupbit;

  // contacts are found from each pair's own radii; the force cutoff is the largest radius sum
  double local_max = 0.0;
  const double *radius = atom->radius;
  for (int i = 0; i < atom->nlocal; i++) local_max = MAX(local_max, radius[i]);
  MPI_Allreduce(&local_max, &max_radius, 1, MPI_DOUBLE, MPI_MAX, world);
}

/* ---------------------------------------------------------------------- */

double PairRingContact::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    if (setflag[i][i] == 0 || setflag[j][j] == 0)
      error->all(FLERR, "Pair ring/contact coefficients for types {} {} are not set", i, j);
    // geometric mixing, as pair granular mixes its sub-model coefficients
    const Params &a = params[i][i];
    const Params &b = params[j][j];
    if (a.per_pair != b.per_pair)
      error->all(FLERR, "Pair ring/contact coefficients of types {} and {}: both or neither need 'reff'", i, j);
    Params p;
    p.kn = sqrt(a.kn * b.kn);
    p.restitution = sqrt(a.restitution * b.restitution);
    const double logcor = log(p.restitution);
    p.damp = -2 * logcor / sqrt(MY_PI * MY_PI + logcor * logcor);
    p.kt = sqrt(a.kt * b.kt);
    p.xt = sqrt(a.xt * b.xt);
    p.mu = sqrt(a.mu * b.mu);
    p.kr = sqrt(a.kr * b.kr);
    p.gr = sqrt(a.gr * b.gr);
    p.mur = sqrt(a.mur * b.mur);
    p.ktw = sqrt(a.ktw * b.ktw);
    p.gtw = sqrt(a.gtw * b.gtw);
    p.mutw = sqrt(a.mutw * b.mutw);
    p.strength = sqrt(a.strength * b.strength);
    p.beta = sqrt(a.beta * b.beta);
    p.per_pair = a.per_pair;
    params[i][j] = p;
  }
  params[j][i] = params[i][j];
  return 2.0 * max_radius;
}

/* ---------------------------------------------------------------------- */

void PairRingContact::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  const bool history_update = update->setupflag == 0;
  const double dt = update->dt;

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const double *special_lj = force->special_lj;
  const int freeze_bit = freeze_group_bit;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  NeighHistoryLayout *hist = history_of(fix_history);
  int **firsttouch = hist->firstflag;
  double **firsthistory = hist->firstvalue;

  const bool tally = eflag_global;
  double ncontact = 0.0, nslide = 0.0, nroll = 0.0, ntwist = 0.0;
  double weight = 1.0;
  const bool stress = stress_tally && history_update;    // not in setup: its forces repeat the last step's
  double stress_local[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    const double *xi = x[i];
    const double radi = radius[i];
    int *touch = firsttouch[i];
    double *allhistory = firsthistory[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const Params *prow = params[itype];

    for (int jj = 0; jj < jnum; jj++) {
      int j = jlist[jj];
      const double factor_lj = special_lj[sbmask(j)];
      j &= NEIGHMASK;
      if (factor_lj == 0) continue;

      const double *xj = x[j];
      double dx[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
      const double rsq = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
      const double radj = radius[j];
      const double radsum = radi + radj;
      double *history = &allhistory[SIZE_HISTORY * jj];

      if (!(rsq < radsum * radsum)) {
        // not in contact: forget the history (it is already zero if the pair was not touching)
        if (touch[jj]) {
          touch[jj] = 0;
          for (int k = 0; k < SIZE_HISTORY; k++) history[k] = 0.0;
        }
        continue;
      }
      touch[jj] = 1;
      if (tally) {
        weight = (newton_pair || j < nlocal) ? 1.0 : 0.5;    // newton off: a pair across ranks is on both
        ncontact += weight;
      }

      const Params &p = prow[type[j]];
      const double Reff = radi * radj / radsum;

      double meff;
      {
        const double mi = rmass[i];
        const double mj = rmass[j];
        meff = mi * mj / (mi + mj);
        if (mask[i] & freeze_bit) meff = mj;
        if (mask[j] & freeze_bit) meff = mi;
      }

      // geometry and relative velocities (GranularModel::calculate_forces)
      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      const double delta = radsum - r;
      const double nx[3] = {rinv * dx[0], rinv * dx[1], rinv * dx[2]};
      const double *vi = v[i];
      const double *vj = v[j];
      const double vr[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
      const double vnnr = dot3(vr, nx);
      const double vt[3] = {vr[0] - vnnr * nx[0], vr[1] - vnnr * nx[1], vr[2] - vnnr * nx[2]};
      const double *wi = omega[i];
      const double *wj = omega[j];
      const double wr[3] = {radi * wi[0] + radj * wj[0], radi * wi[1] + radj * wj[1],
                            radi * wi[2] + radj * wj[2]};
      double temp[3];
      cross3(wr, nx, temp);
      const double vtr[3] = {vt[0] - temp[0], vt[1] - temp[1], vt[2] - temp[2]};

      // normal: hooke + coeff_restitution damping
      const double Fnormal = p.kn * delta;
      double sqrt1;
      if (delta > 0.0) sqrt1 = MAX(0.0, meff * Fnormal / delta);
      else sqrt1 = 0.0;
      const double damp_prefactor = p.damp * sqrt(sqrt1);
      const double Fdamp = -damp_prefactor * vnnr;
      const double Fntot = Fnormal + Fdamp;
      const double Fncrit = fabs(Fntot);

      // tangential: linear_history with Coulomb cap mu |F_n|
      double fs[3];
      {
        const double damp = p.xt * damp_prefactor;
        const double Fscrit = Fncrit * p.mu;
        const double k = p.kt;
        double *h = history;
        if (history_update) {
          const double rsht = dot3(h, nx);
          if ((fabs(rsht) * k) > (EPSILON * Fscrit)) rotate_rescale(h, nx);
          h[0] = h[0] + dt * vtr[0];
          h[1] = h[1] + dt * vtr[1];
          h[2] = h[2] + dt * vtr[2];
        }
        const double fdamp[3] = {-damp * vtr[0], -damp * vtr[1], -damp * vtr[2]};
        fs[0] = -k * h[0] + fdamp[0];
        fs[1] = -k * h[1] + fdamp[1];
        fs[2] = -k * h[2] + fdamp[2];
        const double magfs = len3(fs);
        if (magfs > Fscrit) {
          if (tally) nslide += weight;
          if (len3(h) != 0.0) {
            const double scale = Fscrit * (1.0 / magfs);    // the wheel's granular: Fscrit * magfs_inv
            fs[0] *= scale;
            fs[1] *= scale;
            fs[2] *= scale;
            const double kinv = -1.0 / k;
            h[0] = (fs[0] - fdamp[0]) * kinv;
            h[1] = (fs[1] - fdamp[1]) * kinv;
            h[2] = (fs[2] - fdamp[2]) * kinv;
          } else {
            fs[0] = fs[1] = fs[2] = 0.0;
          }
        }
      }

      // force on i: normal (with the bridge cohesion, outside the caps) + tangential
      // (beta R_eff from the R_eff above: cohesion/bridge's own beta R_i R_j / (R_i + R_j) differs by round-off)
      const double beta_reff = p.beta * Reff;
      const double fcohesion = RingLMP::bridge_force(p.strength, beta_reff);
      double forces[3];
      if (fcohesion > 0.0) {
        const double fn = Fntot - fcohesion;
        forces[0] = fn * nx[0] + fs[0];
        forces[1] = fn * nx[1] + fs[1];
        forces[2] = fn * nx[2] + fs[2];
      } else {
        forces[0] = Fntot * nx[0] + fs[0];
        forces[1] = Fntot * nx[1] + fs[1];
        forces[2] = Fntot * nx[2] + fs[2];
      }

      // torques of the tangential force about each centre (lever arm to the contact point)
      double torquesi[3], torquesj[3];
      cross3(nx, fs, temp);
      {
        const double di = radi - 0.5 * delta;
        const double dj = radj - 0.5 * delta;
        torquesi[0] = -temp[0] * di;
        torquesi[1] = -temp[1] * di;
        torquesi[2] = -temp[2] * di;
        torquesj[0] = -temp[0] * dj;
        torquesj[1] = -temp[1] * dj;
        torquesj[2] = -temp[2] * dj;
      }

      const double relrot[3] = {wi[0] - wj[0], wi[1] - wj[1], wi[2] - wj[2]};

      // rolling: sds
      {
        const double vrl[3] = {Reff * (relrot[1] * nx[2] - relrot[2] * nx[1]),
                               Reff * (relrot[2] * nx[0] - relrot[0] * nx[2]),
                               Reff * (relrot[0] * nx[1] - relrot[1] * nx[0])};
        const double k = p.kr;
        const double gamma = p.per_pair ? p.gr * damp_prefactor : p.gr;
        const double Frcrit = p.mur * Fncrit;
        double h[3] = {history[3], history[4], history[5]};
        if (history_update) {
          const double rolldotn = dot3(h, nx);
          if ((fabs(rolldotn) * k) > (EPSILON * Frcrit)) rotate_rescale(h, nx);
          h[0] = h[0] + dt * vrl[0];
          h[1] = h[1] + dt * vrl[1];
          h[2] = h[2] + dt * vrl[2];
        }
        double fr[3] = {-k * h[0] + -gamma * vrl[0], -k * h[1] + -gamma * vrl[1], -k * h[2] + -gamma * vrl[2]};
        const double magfr = len3(fr);
        if (magfr > Frcrit) {
          if (tally) nroll += weight;
          if (len3(h) != 0.0) {
            const double k_inv = 1.0 / k;
            const double magfr_inv = 1.0 / magfr;
            const double s = -Frcrit * k_inv * magfr_inv;
            const double g = -gamma * k_inv;
            h[0] = s * fr[0] + g * vrl[0];
            h[1] = s * fr[1] + g * vrl[1];
            h[2] = s * fr[2] + g * vrl[2];
            const double scale = Frcrit * magfr_inv;
            fr[0] *= scale;
            fr[1] *= scale;
            fr[2] *= scale;
          } else {
            fr[0] = fr[1] = fr[2] = 0.0;
          }
        }
        if (history_update) {
          history[3] = h[0];
          history[4] = h[1];
          history[5] = h[2];
        }
        double torroll[3];
        cross3(nx, fr, torroll);
        torroll[0] *= Reff;
        torroll[1] *= Reff;
        torroll[2] *= Reff;
        torquesi[0] = torquesi[0] + torroll[0];
        torquesi[1] = torquesi[1] + torroll[1];
        torquesi[2] = torquesi[2] + torroll[2];
        torquesj[0] = torquesj[0] - torroll[0];
        torquesj[1] = torquesj[1] - torroll[1];
        torquesj[2] = torquesj[2] - torroll[2];
      }

      // twisting: sds
      {
        double ktw = p.ktw, gtw = p.gtw, mutw = p.mutw;
        if (p.per_pair) {
          const double reffsq = Reff * Reff;
          ktw *= reffsq;
          gtw *= damp_prefactor * reffsq;
          mutw *= Reff;
        }
        const double magtwist = dot3(relrot, nx);
        if (history_update) history[6] += magtwist * dt;
        double magtortwist = -ktw * history[6] - gtw * magtwist;
        const double signtwist = (magtwist > 0) - (magtwist < 0);
        const double Mtcrit = mutw * Fncrit;
        if (fabs(magtortwist) > Mtcrit) {
          if (tally) ntwist += weight;
          history[6] = (Mtcrit * signtwist - gtw * magtwist) / ktw;
          magtortwist = -Mtcrit * signtwist;
        }
        torquesi[0] = torquesi[0] + magtortwist * nx[0];
        torquesi[1] = torquesi[1] + magtortwist * nx[1];
        torquesi[2] = torquesi[2] + magtortwist * nx[2];
        torquesj[0] = torquesj[0] - magtortwist * nx[0];
        torquesj[1] = torquesj[1] - magtortwist * nx[1];
        torquesj[2] = torquesj[2] - magtortwist * nx[2];
      }

      if (factor_lj != 1.0) {
        for (int k = 0; k < 3; k++) {
          forces[k] *= factor_lj;
          torquesi[k] *= factor_lj;
          torquesj[k] *= factor_lj;
        }
      }

      double *fi = f[i];
      fi[0] = fi[0] + forces[0];
      fi[1] = fi[1] + forces[1];
      fi[2] = fi[2] + forces[2];
      double *ti = torque[i];
      ti[0] = ti[0] + torquesi[0];
      ti[1] = ti[1] + torquesi[1];
      ti[2] = ti[2] + torquesi[2];
      if (newton_pair || j < nlocal) {
        double *fj = f[j];
        fj[0] = fj[0] - forces[0];
        fj[1] = fj[1] - forces[1];
        fj[2] = fj[2] - forces[2];
        double *tj = torque[j];
        tj[0] = tj[0] + torquesj[0];
        tj[1] = tj[1] + torquesj[1];
        tj[2] = tj[2] + torquesj[2];
      }

      if (stress) {
        const double share = (newton_pair || j < nlocal) ? 1.0 : 0.5;
        for (int a = 0; a < 3; a++) {
          const double da = share * dx[a];
          stress_local[3 * a] += da * forces[0];
          stress_local[3 * a + 1] += da * forces[1];
          stress_local[3 * a + 2] += da * forces[2];
        }
      }

      if (evflag) {
        const double evdwl = eflag ? -fcohesion * delta * factor_lj : 0.0;
        ev_tally_xyz(i, j, nlocal, newton_pair, evdwl, 0.0, forces[0], forces[1], forces[2], dx[0], dx[1],
                     dx[2]);
      }
    }
  }

  if (stress) {
    for (int k = 0; k < 9; k++) stress_sum[k] += stress_local[k];
    stress_sum[9] += 1.0;
  }

  if (tally) {
    pvector[0] = ncontact;
    pvector[1] = nslide;
    pvector[2] = nroll;
    pvector[3] = ntwist;
  }
}

/* ----------------------------------------------------------------------
   "collisional_stress": the accumulator (10 doubles, see the header);
   asking for it switches the accumulation on
------------------------------------------------------------------------- */

void *PairRingContact::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "collisional_stress") == 0) {
    stress_tally = true;
    return (void *) stress_sum;
  }
  return nullptr;
}

/* ---------------------------------------------------------------------- */

double PairRingContact::memory_usage()
{
  const double np1 = atom->ntypes + 1;
  return Pair::memory_usage() + np1 * np1 * sizeof(Params);
}
