/* ----------------------------------------------------------------------
   ringlmp: pair style ring/contact -- see pair_ring_contact.h for the
   equations and units. One neighbor loop, one history array, two laws.

   The granular law follows pair granular's sub-models (gran_sub_mod_
   normal/damping/tangential/rolling/twisting.cpp and GranularModel::
   calculate_forces of LAMMPS 22 Jul 2025), so that without cohesion its
   forces equal granular's to round-off. The pkdgrav law follows DoDEM of
   pkdgrav (smoothfcn.c); docs/contact_model.md maps each step to it.
------------------------------------------------------------------------- */

#include "pair_ring_contact.h"
#include "pkdgrav_batch.h"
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
const char *const PKDGRAV_HISTORY_ID = "NEIGH_HISTORY_RING_PKDGRAV";    // never read as the granular law's history
const char *const DUMMY_ID = "NEIGH_HISTORY_RING_CONTACT_DUMMY";
constexpr int SIZE_HISTORY = 9;    // tangential 0-2, rolling 3-5, twisting 6 (7, 8 unused), as pair granular
constexpr int NPARAMS_PKDGRAV = 9;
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

// what a spring-dashpot-slider does when its force passes the limit
enum AtLimit {
  RESCALE,    // pair granular: the force is scaled to the limit, the spring set so spring + dashpot = the limit
  RESET,      // pkdgrav's sliding: the spring is zeroed, the force is the dashpot capped at the limit
  HOLD        // pkdgrav's rolling and twisting: the spring alone is compared; past the limit the force is the limit
              // along the spring, without dashpot, and the step's increment is taken back
};

// One spring-dashpot-slider of the granular law on history vector h (length units), driven by the relative
// velocity vel: h <- h + dt vel (if advance), f = -k h - gamma vel, limited to |f| <= crit. h is changed at the
// limit only if write_back. Returns whether the limit was reached.
template <AtLimit rule>
inline bool slide(double *h, const double *vel, double k, double gamma, double crit, double dt, bool advance,
                  bool write_back, double *f)
{
  if (advance) {
    h[0] = h[0] + dt * vel[0];
    h[1] = h[1] + dt * vel[1];
    h[2] = h[2] + dt * vel[2];
  }
  const double fdamp[3] = {-gamma * vel[0], -gamma * vel[1], -gamma * vel[2]};
  if constexpr (rule == HOLD) {
    const double spring[3] = {-k * h[0], -k * h[1], -k * h[2]};
    const double magspring = len3(spring);
    if (magspring > crit) {
      const double scale = crit / magspring;
      for (int c = 0; c < 3; c++) f[c] = spring[c] * scale;
      if (advance && write_back)
        for (int c = 0; c < 3; c++) h[c] -= dt * vel[c];
      return true;
    }
    for (int c = 0; c < 3; c++) f[c] = spring[c] + fdamp[c];
    return false;
  }
  f[0] = -k * h[0] + fdamp[0];
  f[1] = -k * h[1] + fdamp[1];
  f[2] = -k * h[2] + fdamp[2];
  const double magf = len3(f);
  if (!(magf > crit)) return false;
  if constexpr (rule == RESET) {
    const double magdamp = len3(fdamp);
    const double scale = magdamp > crit ? crit / magdamp : 1.0;
    for (int c = 0; c < 3; c++) f[c] = fdamp[c] * scale;
    if (write_back) h[0] = h[1] = h[2] = 0.0;
    return true;
  }
  if (len3(h) != 0.0) {
    const double scale = crit * (1.0 / magf);    // the wheel's granular: Fscrit * magfs_inv
    f[0] *= scale;
    f[1] *= scale;
    f[2] *= scale;
    if (write_back) {
      const double kinv = -1.0 / k;
      h[0] = (f[0] - fdamp[0]) * kinv;
      h[1] = (f[1] - fdamp[1]) * kinv;
      h[2] = (f[2] - fdamp[2]) * kinv;
    }
  } else {
    f[0] = f[1] = f[2] = 0.0;
  }
  return true;
}

}    // namespace

/* ---------------------------------------------------------------------- */

PairRingContact::PairRingContact(LAMMPS *lmp) :
    Pair(lmp), params(nullptr), law(GRANULAR), slide_reset(false), limits_hold(false), symmetric_transfer(false),
    inner(1), size_history(SIZE_HISTORY), max_radius(0.0), fix_history(nullptr), freeze_group_bit(0),
    stress_tally(false), stress_sample(1), batch(new RingLMP::PkdgravBatch), counted_step(-1), calls_of_step(0)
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
  nondefault_history_transfer = 0;    // as pair granular (settings: the pkdgrav law and 'transfer symmetric')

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
  delete batch;
  delete[] pvector;
  if (fix_history) modify->delete_fix(fix_history->id);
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
  if (fix_history) error->all(FLERR, "pair_style ring/contact: its law cannot change after a run (clear first)");
  law = GRANULAR;
  slide_reset = limits_hold = symmetric_transfer = false;
  inner = 1;
  bool granular_keyword = false;
  int iarg = 0;
  if (iarg < narg && strcmp(arg[iarg], "pkdgrav") == 0) {
    law = PKDGRAV;
    iarg++;
  }
  auto choose = [&](const char *keyword, const char *no, const char *yes) -> bool {
    if (iarg + 1 >= narg)
      error->all(FLERR, "pair_style ring/contact: keyword {} needs a value ({} or {})", keyword, no, yes);
    const char *value = arg[iarg + 1];
    iarg += 2;
    if (strcmp(value, no) == 0) return false;
    if (strcmp(value, yes) == 0) return true;
    error->all(FLERR, "pair_style ring/contact: {} {}: allowed values are {} and {}", keyword, value, no, yes);
    return false;
  };
  while (iarg < narg) {
    const char *word = arg[iarg];
    if (strcmp(word, "sliding") == 0) {
      slide_reset = choose("sliding", "held", "reset");
      granular_keyword = true;
    } else if (strcmp(word, "limits") == 0) {
      limits_hold = choose("limits", "rescale", "hold");
      granular_keyword = true;
    } else if (strcmp(word, "transfer") == 0) {
      symmetric_transfer = choose("transfer", "lammps", "symmetric");
      granular_keyword = true;
    } else if (strcmp(word, "inner") == 0) {
      if (law != PKDGRAV) error->all(FLERR, "pair_style ring/contact: keyword inner applies to the pkdgrav law only");
      if (iarg + 1 >= narg) error->all(FLERR, "pair_style ring/contact: keyword inner needs a value");
      inner = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (inner < 1) error->all(FLERR, "pair_style ring/contact: inner = {} must be an integer >= 1", arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR, "pair_style ring/contact: unknown keyword '{}' (allowed: pkdgrav first, then sliding, "
                 "limits, transfer for the granular law, inner for the pkdgrav law)", word);
    }
  }
  if (law == PKDGRAV && granular_keyword)
    error->all(FLERR, "pair_style ring/contact pkdgrav: the keywords sliding, limits and transfer apply to the "
               "granular law only (the pkdgrav law has pkdgrav's rules)");
  size_history = law == PKDGRAV ? RingLMP::PKDGRAV_HISTORY : SIZE_HISTORY;
  nondefault_history_transfer = (law == PKDGRAV || symmetric_transfer) ? 1 : 0;
}

/* ----------------------------------------------------------------------
   a contact's history as the other atom of the pair sees it: the
   tangential spring (and pkdgrav's normal and rolling angle) change sign;
   granular's rolling (R_eff w_r x n) and both laws' twist (w_r . n) do not
------------------------------------------------------------------------- */

void PairRingContact::transfer_history(double *source, double *target, int, int)
{
  for (int k = 0; k < size_history; k++) target[k] = -source[k];
  if (law == PKDGRAV) {
    target[6] = source[6];
  } else if (symmetric_transfer) {
    for (int k = 3; k < 7; k++) target[k] = source[k];
  }
}

namespace {

// pkdgrav's dashpot from a restitution e and a stiffness k, per sqrt(reduced mass): 2 |ln e| sqrt(k/(pi^2 + ln^2 e))
double dashpot_per_root_mass(double e, double k)
{
  const double log_e = log(e);
  return 2.0 * fabs(log_e) * sqrt(k / (MY_PI * MY_PI + log_e * log_e));
}

void pkdgrav_dashpots(PairRingContact::Params &p)
{
  p.cn_per_root_mass = dashpot_per_root_mass(p.restitution, p.kn);
  p.ct_per_root_mass = dashpot_per_root_mass(p.restitution_t, p.kt);
}

}    // namespace

/* ----------------------------------------------------------------------
   pair_coeff I J kn kt en et mu_s mu_r mu_t beta c   (the pkdgrav law)
------------------------------------------------------------------------- */

void PairRingContact::coeff_pkdgrav(int narg, char **arg)
{
  if (narg != 2 + NPARAMS_PKDGRAV)
    error->all(FLERR, "Incorrect args for pair_coeff ring/contact (pkdgrav law): expected 'I J kn kt en et mu_s mu_r "
               "mu_t beta c' ({} arguments), got {}", 2 + NPARAMS_PKDGRAV, narg);
  static const char *const names[NPARAMS_PKDGRAV] = {
      "normal stiffness kn", "tangential stiffness kt", "normal restitution en", "tangential restitution et",
      "sliding friction mu_s", "rolling friction mu_r", "twisting friction mu_t", "shape parameter beta",
      "cohesive strength c"};
  double value[NPARAMS_PKDGRAV];
  for (int k = 0; k < NPARAMS_PKDGRAV; k++) {
    value[k] = utils::numeric(FLERR, arg[2 + k], false, lmp);
    if (!std::isfinite(value[k]) || value[k] < 0.0)
      error->all(FLERR, "pair_coeff ring/contact: {} = {} must be a finite number >= 0", names[k], arg[2 + k]);
  }
  for (int k : {0, 1})
    if (value[k] == 0.0) error->all(FLERR, "pair_coeff ring/contact: {} = {} must be > 0", names[k], arg[2 + k]);
  for (int k : {2, 3, 7})
    if (value[k] <= 0.0 || value[k] > 1.0)
      error->all(FLERR, "pair_coeff ring/contact: {} = {} must be in (0, 1]", names[k], arg[2 + k]);
  if (!allocated) allocate();
  Params p;
  memset(&p, 0, sizeof(p));
  p.kn = value[0];
  p.kt = value[1];
  p.restitution = value[2];
  p.restitution_t = value[3];
  p.mu = value[4];
  p.mu_roll = value[5];
  p.mu_twist = value[6];
  p.beta = value[7];
  p.strength = value[8];
  pkdgrav_dashpots(p);
  set_coefficients(arg, p);
}

/* ----------------------------------------------------------------------
   pair_coeff I J kn e kt xt mu kr gr mur ktw gtw mutw c beta [reff]   (the granular law)
------------------------------------------------------------------------- */

void PairRingContact::coeff(int narg, char **arg)
{
  if (law == PKDGRAV) {
    coeff_pkdgrav(narg, arg);
    return;
  }
  const bool per_pair = narg == 3 + NPARAMS && strcmp(arg[2 + NPARAMS], "reff") == 0;
  if (narg != 2 + NPARAMS && !per_pair)
    error->all(FLERR, "Incorrect args for pair_coeff ring/contact: expected 'I J kn e kt xt mu kr gr mur ktw "
               "gtw mutw c beta [reff]' ({} or {} arguments), got {}", 2 + NPARAMS, 3 + NPARAMS, narg);
  if (!allocated) allocate();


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
  memset(&p, 0, sizeof(p));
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
  set_coefficients(arg, p);
}

/* ----------------------------------------------------------------------
   the coefficients of the type pairs pair_coeff's I J (arg[0], arg[1]) name
------------------------------------------------------------------------- */

void PairRingContact::set_coefficients(char **arg, const Params &p)
{
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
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
  // the contact step is the LAMMPS step / inner, and the energy is tallied on a step's inner-th call
  if (inner > 1 && !utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Pair style ring/contact: inner {} needs run_style respa with {} inner steps", inner, inner);

  neighbor->add_request(this, NeighConst::REQ_SIZE | NeighConst::REQ_HISTORY);

  // first init: the history fix replaces the placeholder; a restart file's history for this ID and
  // style is unpacked into it when it is created
  const char *history_id = law == PKDGRAV ? PKDGRAV_HISTORY_ID : HISTORY_ID;
  if (fix_history == nullptr) {
    if (modify->get_fix_by_id(history_id))
      error->all(FLERR, "Pair style ring/contact: fix {} exists already (pair granular in the same run?)",
                 history_id);
    Fix *fix = modify->replace_fix(DUMMY_ID,
                                   std::string(history_id) + " all NEIGH_HISTORY " + std::to_string(size_history), 1);
    NeighHistoryLayout *layout = history_of(fix);
    // a fresh FixNeighHistory has pair == nullptr and use_bit_flag == 1 (restart data may already have
    // been unpacked, so its per-neighbor pointers are not checked)
    if (strcmp(fix->style, "NEIGH_HISTORY") != 0 || layout->pair != nullptr || layout->use_bit_flag != 1 ||
        layout->dnum != size_history || layout->dnumbytes != size_history * (int) sizeof(double) ||
        layout->newton_pair != force->newton_pair)
      error->all(FLERR, "Pair style ring/contact: fix NEIGH_HISTORY of this LAMMPS build does not have the "
                 "data layout of LAMMPS 22 Jul 2025 (plugins/pair_ring_contact.cpp)");
    layout->pair = this;
    fix_history = fix;
  } else {
    fix_history = modify->get_fix_by_id(history_id);
    if (!fix_history) error->all(FLERR, "Pair style ring/contact: could not find its fix {}", history_id);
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
    memset(&p, 0, sizeof(p));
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
    p.restitution_t = sqrt(a.restitution_t * b.restitution_t);
    p.mu_roll = sqrt(a.mu_roll * b.mu_roll);
    p.mu_twist = sqrt(a.mu_twist * b.mu_twist);
    if (law == PKDGRAV) pkdgrav_dashpots(p);
    params[i][j] = p;
  }
  params[j][i] = params[i][j];
  return 2.0 * max_radius;
}

/* ---------------------------------------------------------------------- */

void PairRingContact::compute(int eflag, int vflag)
{
  if (law == PKDGRAV) compute_pkdgrav(eflag, vflag);
  else compute_granular(eflag, vflag);
}

/* ----------------------------------------------------------------------
   what a compute() adds up, for either law: energy, virial and the limit
   counts only where LAMMPS reads them (under rRESPA a LAMMPS step makes
   `inner` calls, and each call's ev_init zeroes what the call before it
   tallied); the collisional stress not in setup (its forces repeat the
   last step's) and only on the contact steps fix ring/stress samples
------------------------------------------------------------------------- */

PairRingContact::Sums PairRingContact::begin_sums(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  Sums sums;
  const bool read_call = last_call_of_step();
  sums.energy = evflag && read_call;
  sums.limits = eflag_global && read_call;
  sums.stress = stress_tally && update->setupflag == 0 && stress_sample;
  return sums;
}

// one contact's force on i (forces) and torques on i and j, scaled by the special-bond factor, added to i and, if
// j is here (newton on, or j local; newton off computes a pair across ranks on both), to j; its stress, energy and
// virial, and its limits
inline void PairRingContact::add_contact(Sums &sums, int i, int j, const double *dx, double *forces,
                                         double *torquesi, double *torquesj, double factor_lj,
                                         double cohesion_energy, bool sliding, bool rolling, bool twisting)
{
  const int nlocal = atom->nlocal;
  const bool j_here = force->newton_pair || j < nlocal;
  if (sums.limits) {
    const double weight = j_here ? 1.0 : 0.5;
    sums.ncontact += weight;
    if (sliding) sums.nslide += weight;
    if (rolling) sums.nroll += weight;
    if (twisting) sums.ntwist += weight;
  }
  if (factor_lj != 1.0) {
    for (int a = 0; a < 3; a++) {
      forces[a] *= factor_lj;
      torquesi[a] *= factor_lj;
      torquesj[a] *= factor_lj;
    }
  }
  double *fi = atom->f[i], *ti = atom->torque[i];
  for (int a = 0; a < 3; a++) {
    fi[a] = fi[a] + forces[a];
    ti[a] = ti[a] + torquesi[a];
  }
  if (j_here) {
    double *fj = atom->f[j], *tj = atom->torque[j];
    for (int a = 0; a < 3; a++) {
      fj[a] = fj[a] - forces[a];
      tj[a] = tj[a] + torquesj[a];
    }
  }
  if (sums.stress) {
    const double share = j_here ? 1.0 : 0.5;
    for (int a = 0; a < 3; a++) {
      const double da = share * dx[a];
      sums.stress_local[3 * a] += da * forces[0];
      sums.stress_local[3 * a + 1] += da * forces[1];
      sums.stress_local[3 * a + 2] += da * forces[2];
    }
  }
  if (sums.energy) {
    const double evdwl = eflag_either ? -cohesion_energy * factor_lj : 0.0;
    ev_tally_xyz(i, j, nlocal, force->newton_pair, evdwl, 0.0, forces[0], forces[1], forces[2], dx[0], dx[1], dx[2]);
  }
}

void PairRingContact::end_sums(const Sums &sums)
{
  if (sums.stress) {
    for (int k = 0; k < 9; k++) stress_sum[k] += sums.stress_local[k];
    stress_sum[9] += 1.0;
  }
  if (sums.limits) {
    pvector[0] = sums.ncontact;
    pvector[1] = sums.nslide;
    pvector[2] = sums.nroll;
    pvector[3] = sums.ntwist;
  }
}

/* ---------------------------------------------------------------------- */

void PairRingContact::compute_granular(int eflag, int vflag)
{
  Sums sums = begin_sums(eflag, vflag);

  const bool history_update = update->setupflag == 0;
  const double dt = update->dt;

  double **x = atom->x;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const double *special_lj = force->special_lj;
  const int freeze_bit = freeze_group_bit;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  NeighHistoryLayout *hist = history_of(fix_history);
  int **firsttouch = hist->firstflag;
  double **firsthistory = hist->firstvalue;
  const int nhistory = size_history;

  Contact c;
  c.advance = history_update;
  c.dt = dt;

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
      double *dx = c.dx;
      dx[0] = xi[0] - xj[0];
      dx[1] = xi[1] - xj[1];
      dx[2] = xi[2] - xj[2];
      c.rsq = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
      const double radj = radius[j];
      const double radsum = radi + radj;
      double *history = &allhistory[nhistory * jj];

      if (!(c.rsq < radsum * radsum)) {
        // not in contact: forget the history (it is already zero if the pair was not touching)
        if (touch[jj]) {
          touch[jj] = 0;
          for (int k = 0; k < nhistory; k++) history[k] = 0.0;
        }
        continue;
      }
      touch[jj] = 1;

      c.i = i;
      c.j = j;
      c.radi = radi;
      c.radj = radj;
      c.history = history;
      {
        const double mi = rmass[i];
        const double mj = rmass[j];
        c.mi = mi;
        c.mj = mj;
        c.frozen_i = (mask[i] & freeze_bit) != 0;
        c.frozen_j = (mask[j] & freeze_bit) != 0;
      }
      contact_granular(prow[type[j]], c);
      add_contact(sums, i, j, c.dx, c.forces, c.torquesi, c.torquesj, factor_lj, c.cohesion_energy, c.sliding,
                  c.rolling, c.twisting);
    }
  }
  end_sums(sums);
}

/* ----------------------------------------------------------------------
   one contact of the granular law (pair granular's arithmetic)
------------------------------------------------------------------------- */

void PairRingContact::contact_granular(const Params &p, Contact &c)
{
  const int i = c.i, j = c.j;
  const double radi = c.radi, radj = c.radj;
  const double *dx = c.dx;
  double *history = c.history;
  const double *vi = atom->v[i];
  const double *vj = atom->v[j];
  const double *wi = atom->omega[i];
  const double *wj = atom->omega[j];
  const double radsum = radi + radj;
  const double Reff = radi * radj / radsum;
  double meff = c.mi * c.mj / (c.mi + c.mj);
  if (c.frozen_i) meff = c.mj;
  if (c.frozen_j) meff = c.mi;

  // geometry and relative velocities (GranularModel::calculate_forces)
  const double r = sqrt(c.rsq);
  const double rinv = 1.0 / r;
  const double delta = radsum - r;
  const double nx[3] = {rinv * dx[0], rinv * dx[1], rinv * dx[2]};
  const double vr[3] = {vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]};
  const double vnnr = dot3(vr, nx);
  const double vt[3] = {vr[0] - vnnr * nx[0], vr[1] - vnnr * nx[1], vr[2] - vnnr * nx[2]};
  const double wr[3] = {radi * wi[0] + radj * wj[0], radi * wi[1] + radj * wj[1], radi * wi[2] + radj * wj[2]};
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

  // tangential: linear_history with Coulomb cap mu |F_n| (the history is reset at the cap also in setup)
  double fs[3];
  {
    const double Fscrit = Fncrit * p.mu;
    double *h = history;
    if (c.advance) {
      const double rsht = dot3(h, nx);
      if ((fabs(rsht) * p.kt) > (EPSILON * Fscrit)) rotate_rescale(h, nx);
    }
    const double damp = p.xt * damp_prefactor;
    c.sliding = slide_reset ? slide<RESET>(h, vtr, p.kt, damp, Fscrit, c.dt, c.advance, true, fs)
                            : slide<RESCALE>(h, vtr, p.kt, damp, Fscrit, c.dt, c.advance, true, fs);
  }

  // force on i: normal (with the bridge cohesion, outside the caps) + tangential
  // (beta R_eff from the R_eff above: cohesion/bridge's own beta R_i R_j / (R_i + R_j) differs by round-off)
  const double beta_reff = p.beta * Reff;
  const double fcohesion = RingLMP::bridge_force(p.strength, beta_reff);
  double *forces = c.forces;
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
  c.cohesion_energy = fcohesion * delta;

  // torques of the tangential force about each centre (lever arm to the contact point)
  double *torquesi = c.torquesi, *torquesj = c.torquesj;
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

  // rolling: sds (the history changes at the cap only outside setup)
  {
    const double vrl[3] = {Reff * (relrot[1] * nx[2] - relrot[2] * nx[1]),
                           Reff * (relrot[2] * nx[0] - relrot[0] * nx[2]),
                           Reff * (relrot[0] * nx[1] - relrot[1] * nx[0])};
    const double gamma = p.per_pair ? p.gr * damp_prefactor : p.gr;
    const double Frcrit = p.mur * Fncrit;
    double *h = &history[3];
    if (c.advance) {
      const double rolldotn = dot3(h, nx);
      if ((fabs(rolldotn) * p.kr) > (EPSILON * Frcrit)) rotate_rescale(h, nx);
    }
    double fr[3];
    c.rolling = limits_hold ? slide<HOLD>(h, vrl, p.kr, gamma, Frcrit, c.dt, c.advance, c.advance, fr)
                            : slide<RESCALE>(h, vrl, p.kr, gamma, Frcrit, c.dt, c.advance, c.advance, fr);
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
    if (c.advance) history[6] += magtwist * c.dt;
    const double Mtcrit = mutw * Fncrit;
    double magtortwist;
    if (limits_hold) {
      const double spring = -ktw * history[6];
      c.twisting = fabs(spring) > Mtcrit;
      if (c.twisting) {
        magtortwist = spring > 0.0 ? Mtcrit : -Mtcrit;
        if (c.advance) history[6] -= magtwist * c.dt;
      } else {
        magtortwist = spring - gtw * magtwist;
      }
    } else {
      magtortwist = -ktw * history[6] - gtw * magtwist;
      const double signtwist = (magtwist > 0) - (magtwist < 0);
      c.twisting = fabs(magtortwist) > Mtcrit;
      if (c.twisting) {
        history[6] = (Mtcrit * signtwist - gtw * magtwist) / ktw;
        magtortwist = -Mtcrit * signtwist;
      }
    }
    torquesi[0] = torquesi[0] + magtortwist * nx[0];
    torquesi[1] = torquesi[1] + magtortwist * nx[1];
    torquesi[2] = torquesi[2] + magtortwist * nx[2];
    torquesj[0] = torquesj[0] - magtortwist * nx[0];
    torquesj[1] = torquesj[1] - magtortwist * nx[1];
    torquesj[2] = torquesj[2] - magtortwist * nx[2];
  }
}

/* ----------------------------------------------------------------------
   whether this call's energy and virial are the ones LAMMPS reads: in
   setup and under Verlet every call; under rRESPA (inner M) the M-th call
   of a LAMMPS step (update->ntimestep is advanced before a step's calls)
------------------------------------------------------------------------- */

bool PairRingContact::last_call_of_step()
{
  if (update->setupflag || inner == 1) return true;
  if (update->ntimestep != counted_step) {
    counted_step = update->ntimestep;
    calls_of_step = 0;
  }
  return ++calls_of_step == inner;
}

/* ----------------------------------------------------------------------
   the pkdgrav law (DoDEM, smoothfcn.c; p = i, pn = j): the neighbour loop
   gathers the contacts into batches (pkdgrav_batch.h computes them), and
   each batch is scattered back in the list's order, so the sums of forces,
   torques and stress are those of one contact at a time
------------------------------------------------------------------------- */

void PairRingContact::compute_pkdgrav(int eflag, int vflag)
{
  using RingLMP::PKDGRAV_BATCH;
  using RingLMP::PKDGRAV_HISTORY;
  Sums sums = begin_sums(eflag, vflag);

  const bool history_update = update->setupflag == 0;
  const double dt = update->dt / inner;

  double **x = atom->x;
  double **v = atom->v;
  double **omega = atom->omega;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const double *special_lj = force->special_lj;
  const int freeze_bit = freeze_group_bit;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  NeighHistoryLayout *hist = history_of(fix_history);
  int **firsttouch = hist->firstflag;
  double **firsthistory = hist->firstvalue;

  RingLMP::PkdgravBatch &b = *batch;
  int pair_i[PKDGRAV_BATCH], pair_j[PKDGRAV_BATCH];
  double factor[PKDGRAV_BATCH];
  double *pair_history[PKDGRAV_BATCH];
  int count = 0;
  const Params *batch_params = nullptr;

  // compute the gathered contacts and add their forces, torques, stress and tallies in the gathered order
  auto flush = [&]() {
    RingLMP::pkdgrav_batch(b, count, dt, history_update);

    for (int k = 0; k < count; k++) {
      if (history_update) {
        double *history = pair_history[k];
        for (int h = 0; h < PKDGRAV_HISTORY; h++) history[h] = b.history[h][k];
      }
      double dx[3], forces[3], torquesi[3], torquesj[3];
      for (int a = 0; a < 3; a++) {
        dx[a] = b.dx[a][k];
        forces[a] = b.force[a][k];
        torquesi[a] = b.torque_i[a][k];
        torquesj[a] = b.torque_j[a][k];
      }
      add_contact(sums, pair_i[k], pair_j[k], dx, forces, torquesi, torquesj, factor[k], b.cohesion_energy[k],
                  b.sliding[k] != 0.0, b.rolling[k] != 0.0, b.twisting[k] != 0.0);
    }
    count = 0;
  };

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double *xi = x[i];
    const double radi = radius[i];
    int *touch = firsttouch[i];
    double *allhistory = firsthistory[i];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const Params *prow = params[type[i]];

    for (int jj = 0; jj < jnum; jj++) {
      int j = jlist[jj];
      const double factor_lj = special_lj[sbmask(j)];
      j &= NEIGHMASK;
      if (factor_lj == 0) continue;

      const double *xj = x[j];
      const double dx[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
      const double rsq = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
      const double radj = radius[j];
      const double radsum = radi + radj;
      double *history = &allhistory[PKDGRAV_HISTORY * jj];

      if (!(rsq < radsum * radsum)) {
        // not in contact: forget the history (it is already zero if the pair was not touching)
        if (touch[jj]) {
          touch[jj] = 0;
          for (int k = 0; k < PKDGRAV_HISTORY; k++) history[k] = 0.0;
        }
        continue;
      }
      touch[jj] = 1;

      const Params *p = &prow[type[j]];
      if (p != batch_params) {    // a batch holds pairs of one pair_coeff
        if (count > 0) flush();
        batch_params = p;
        b.kn = p->kn;
        b.kt = p->kt;
        b.cn_per_root_mass = p->cn_per_root_mass;
        b.ct_per_root_mass = p->ct_per_root_mass;
        b.mu = p->mu;
        b.mu_roll = p->mu_roll;
        b.mu_twist = p->mu_twist;
        b.beta = p->beta;
        b.strength = p->strength;
      }
      const int k = count++;
      pair_i[k] = i;
      pair_j[k] = j;
      factor[k] = factor_lj;
      pair_history[k] = history;
      for (int a = 0; a < 3; a++) {
        b.dx[a][k] = dx[a];
        b.vi[a][k] = v[i][a];
        b.vj[a][k] = v[j][a];
        b.wi[a][k] = omega[i][a];
        b.wj[a][k] = omega[j][a];
      }
      b.rsq[k] = rsq;
      b.ri[k] = radi;
      b.rj[k] = radj;
      {
        const double mi = rmass[i], mj = rmass[j];
        double m_red = mi == mj ? 0.5 * mi : mi * mj / (mi + mj);
        if (mask[i] & freeze_bit) m_red = mj;
        if (mask[j] & freeze_bit) m_red = mi;
        b.m_red[k] = m_red;
      }
      for (int h = 0; h < PKDGRAV_HISTORY; h++) b.history[h][k] = history[h];
      if (count == PKDGRAV_BATCH) flush();
    }
  }
  if (count > 0) flush();
  end_sums(sums);
}

/* ----------------------------------------------------------------------
   "collisional_stress": the accumulator (10 doubles, see the header);
   asking for it switches the accumulation on.
   "collisional_stress_sample": the int flag whether the coming contact step
   is sampled (1 unless the caller clears it)
------------------------------------------------------------------------- */

void *PairRingContact::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "collisional_stress") == 0) {
    stress_tally = true;
    return (void *) stress_sum;
  }
  if (strcmp(name, "collisional_stress_sample") == 0) return (void *) &stress_sample;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

double PairRingContact::memory_usage()
{
  const double np1 = atom->ntypes + 1;
  return Pair::memory_usage() + np1 * np1 * sizeof(Params);
}
