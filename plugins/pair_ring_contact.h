/* ----------------------------------------------------------------------
   ringlmp: pair style ring/contact

   The soft-sphere contact model of Lu, Ballouz & Richardson (2018) with
   the constant-force cohesion of their Eqs. 5-6, in one neighbor loop
   with one history array. It computes what

     pair_style hybrid/overlay granular cohesion/bridge
     pair_coeff * * granular hooke kn e damping coeff_restitution
                tangential linear_history kt xt mu
                rolling sds kr gr mur  twisting sds ktw gtw mutw
     pair_coeff * * cohesion/bridge c beta

   computes (LAMMPS 22 Jul 2025), without sub-model dispatch.

   Geometry of a pair i, j in contact (r = |x_i - x_j| < R_i + R_j):
     n = (x_i - x_j) / r, delta = R_i + R_j - r,
     R_eff = R_i R_j / (R_i + R_j), m_eff = m_i m_j / (m_i + m_j)
     (m_eff = m of the other particle if one is in a fix freeze group)
     v_r = v_i - v_j, v_n = (v_r . n) n,
     v_t = v_r - v_n - (R_i w_i + R_j w_j) x n   (relative contact-point velocity)
     w_r = w_i - w_j

   Normal (hooke + coeff_restitution), N:
     F_ne = k_n delta
     F_nd = -eta (v_r . n),  eta = d sqrt(m_eff F_ne / delta),
     d = -2 ln e / sqrt(pi^2 + ln^2 e)
     F_n = F_ne + F_nd;  Coulomb limits use |F_n| (no cohesion in it)
   Tangential (linear_history), history xi_t (length):
     xi_t <- rotate xi_t into the tangent plane (keep |xi_t|), + dt v_t
     F_t = -k_t xi_t - x_t eta v_t;  if |F_t| > mu |F_n|: F_t scaled to
     mu |F_n| and xi_t = -(F_t + x_t eta v_t) / k_t
   Rolling (sds), history xi_r (length), v_rl = R_eff w_r x n:
     xi_r <- rotate into tangent plane, + dt v_rl
     F_r = -k_r xi_r - g_r v_rl;  cap mu_r |F_n| as above;
     torque R_eff n x F_r on i, minus that on j
   Twisting (sds), history psi (rad), w_tw = w_r . n:
     psi += dt w_tw;  M_tw = -k_tw psi - g_tw w_tw;  if |M_tw| > mu_tw |F_n|:
     M_tw = -mu_tw |F_n| sign(w_tw), psi = (mu_tw |F_n| sign(w_tw) - g_tw w_tw) / k_tw;
     torque M_tw n on i, minus that on j
   Cohesion (the cohesion/bridge law), N:
     F_C = c 4 (beta R_eff)^2, attractive along n while in contact; it
     does not enter the Coulomb limits. Energy -F_C delta.
   Force on i: (F_n - F_C) n + F_t; on j the opposite. Torque of F_t:
   -(R_i - delta/2) n x F_t on i, -(R_j - delta/2) n x F_t on j.
   dt is update->dt: under run_style respa the history springs advance by
   the outer step at every inner call, as in pair granular, so k_t, k_r
   and k_tw must be given divided by the inner count M (ringlmp.model.contacts
   does this for both pair styles).

   Units: any consistent set; in units si: k_n, k_t, k_r [N/m], e, x_t,
   mu, mu_r [1], g_r [N s/m], k_tw [N m/rad], g_tw [N m s/rad], mu_tw [m],
   c [Pa], beta [1].

   Syntax (the granular law above):
     pair_style ring/contact [sliding held|reset] [limits rescale|hold]
                             [transfer lammps|symmetric]
     pair_coeff I J kn e kt xt mu kr gr mur ktw gtw mutw c beta [reff]
   The keywords take one part of the pkdgrav law below each (for
   attribution; defaults are pair granular's):
     sliding reset: past the Coulomb limit xi_t = 0 and
       F_t = -min(mu |F_n|, x_t eta |v_t|) v_t/|v_t|;
     limits hold: rolling and twisting compare the spring alone with
       the limit; past it the torque is the limit along the spring, no
       dashpot, and the step's spring increment is taken back;
     transfer symmetric: when the neighbor list hands a contact to the
       other atom, the rolling and twisting springs keep their sign
       (pair granular negates them, which is right only for the
       tangential spring: R_eff w_r x n and w_r . n do not change when
       i and j swap).

   reff (size distributions): the coefficients that depend on the pair
   are given per unit, and each contact scales them with its own
   eta_n = d sqrt(m_eff k_n) and R_eff:
     g_r = gr eta_n, k_tw = ktw R_eff^2, g_tw = gtw eta_n R_eff^2,
     mu_tw = mutw R_eff  (gr, gtw, mutw [1], ktw [N/m]);
   kr and mur are R_eff-free in both modes. Without reff every number is
   used as given (equal particles).

   The pkdgrav law (DoDEM of pkdgrav's smoothfcn.c, DEM_ROTATION_DASHPOT,
   DEM_COHESION, dTangentialSpringDrag = 0, reduced radius; docs/
   contact_model.md has the line-by-line table):
     pair_style ring/contact pkdgrav [inner M]
     pair_coeff I J kn kt en et mu_s mu_r mu_t beta c
   With p = i, pn = j: n = (x_j - x_i)/r, x = R_i + R_j - r,
   l_i = (R_i^2 - R_j^2 + r^2)/(2r), l_j = r - l_i,
   m = m_i m_j/(m_i + m_j), R = R_i R_j/(R_i + R_j),
   C_n = 2|ln en| sqrt(kn m/(pi^2 + ln^2 en)), C_t likewise from kt, et,
   u = v_j - v_i - (l_i w_i + l_j w_j) x n, u_n = (u.n) n, u_t = u - u_n;
   w = w_j - w_i, twist rate w_n = w.n,
   w_roll = w - w_n n + (l_j - l_i)/(2 l_i l_j) n x u;
   springs carried: rotated about the mean normal by the pair's mean
   spin about it, (dt/2)(w_i + w_j).n', then by the rotation taking the
   last step's normal onto n; then xi += u_t dt, theta += w_roll dt,
   psi += w_n dt;
   F_n = -kn x n + C_n u_n, N = |F_n|;
   F_t = kt xi + C_t u_t; if |F_t| > mu_s N: xi = 0,
     F_t = min(mu_s N, C_t |u_t|) u_t/|u_t|;
   M_r = kn (beta R)^2 theta; if |M_r| > mu_r beta R N: M_r scaled to it,
     theta -= w_roll dt; else M_r += C_n (beta R)^2 w_roll;
   M_t = 2 kt (beta R)^2 psi; if |M_t| > mu_t beta R mu_s N:
     M_t = sign(M_t) mu_t beta R mu_s N, psi -= w_n dt;
     else M_t += 2 C_t (beta R)^2 w_n;
   cohesion after the caps: F_n += c 4 (beta R)^2 n.
   Force on i: F_n + F_t, on j the opposite; torque on i
   l_i n x F_t + M_r + M_t n, on j l_j n x F_t - M_r - M_t n.
   dt is the contact step, update->dt / M (M = inner, the rRESPA inner
   steps of a LAMMPS step; no stiffness is divided by M). History: 10
   values (xi 0-2, theta 3-5, psi 6, last normal 7-9) in its own fix
   NEIGH_HISTORY_RING_PKDGRAV; a contact handed to the other atom keeps
   psi and negates the rest. Every coefficient is per pair (any sizes). Units: kn, kt [N/m], en, et, mu_s, mu_r,
   mu_t, beta [1], c [Pa].

   Collisional stress (for fix ring/stress): once a caller has asked for
   it with extract("collisional_stress", dim), every compute() outside
   setup adds sum over contacts of dx_a F_b (dx = x_i - x_j, F the force
   on i, all of normal, tangential and cohesive parts; a 3x3 tensor in
   LAMMPS axes, row a = separation, column b = force, N m) to an
   accumulator of 9 doubles, whose 10th entry counts the compute() calls.
   Under newton off a pair split across ranks adds 1/2 on each. The
   caller resets it; the dynamics do not change.

   compute pair ring/contact gives 4 values (energy steps only): contacts,
   and contacts at the tangential, rolling and twisting limits (a pair
   split across ranks under newton off counts 1/2 on each).

   History: 9 values per contact in fix NEIGH_HISTORY_GRANULAR (style
   NEIGH_HISTORY), laid out as pair granular lays out this sub-model
   combination (tangential 0-2, rolling 3-5, twisting 6 of 6-8), so it is
   restored from restart files, also from those written with pair
   granular. Needs atom_style sphere, comm_modify vel yes; newton on or
   off; not with fix rigid or with pair granular in the same run.
------------------------------------------------------------------------- */

#ifndef RINGLMP_PAIR_RING_CONTACT_H
#define RINGLMP_PAIR_RING_CONTACT_H

#include "pair.h"

namespace RingLMP {
struct PkdgravBatch;
}

namespace LAMMPS_NS {

class PairRingContact : public Pair {
 public:
  PairRingContact(class LAMMPS *);
  ~PairRingContact() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  double memory_usage() override;
  void *extract(const char *, int &) override;
  void transfer_history(double *, double *, int, int) override;

  // per type pair coefficients, as given (springs already divided by M under rRESPA)
  struct Params {
    double kn, restitution, damp;    // damp = -2 ln e / sqrt(pi^2 + ln^2 e)
    double kt, xt, mu;
    double kr, gr, mur;
    double ktw, gtw, mutw;
    double strength, beta;
    int per_pair;    // "reff" keyword: gr, gtw scale with the pair's eta_n; ktw, gtw with R_eff^2, mutw with R_eff
    // the pkdgrav law (with kn, kt, mu, strength, beta, restitution above): its tangential restitution, C_n and
    // C_t per sqrt(reduced mass) [kg^1/2 s^-1], rolling and twisting friction
    double restitution_t, cn_per_root_mass, ct_per_root_mass, mu_roll, mu_twist;
  };

  enum Law { GRANULAR, PKDGRAV };

 protected:
  Params **params;
  Law law;
  bool slide_reset;          // granular law: sliding zeroes the tangential spring (pkdgrav's rule)
  bool limits_hold;          // granular law: rolling/twisting limits as pkdgrav (spring held, no dashpot)
  bool symmetric_transfer;   // granular law: rolling/twisting springs keep their sign when the pair is handed over
  int inner;                 // pkdgrav law: contact steps per LAMMPS step (rRESPA inner level)
  int size_history;
  double max_radius;         // largest radius of any atom at init
  class Fix *fix_history;    // the fix NEIGH_HISTORY holding the contact history
  int freeze_group_bit;
  bool stress_tally;          // accumulate the collisional stress (a fix asked for it)
  double stress_sum[10];      // sum dx_a F_b, row-major 3x3 (LAMMPS axes), then the number of sampled compute() calls
  int stress_sample;          // 1: this contact step is sampled (fix ring/stress contact_every sets it; default 1)

  void allocate();
  void coeff_pkdgrav(int, char **);
  void set_coefficients(char **, const Params &);
  // one contact in, its forces and torques out
  struct Contact {
    int i, j;
    double dx[3], rsq, radi, radj, mi, mj;
    bool frozen_i, frozen_j, advance;    // advance: update the history (not in setup)
    double dt;                           // contact step
    double *history;
    double forces[3], torquesi[3], torquesj[3];    // on i; torque on j
    double cohesion_energy;                        // F_C x overlap, J
    bool sliding, rolling, twisting;               // at the limits
  };
  // what a compute() adds up over its contacts (begin_sums: which sums this call makes)
  struct Sums {
    bool energy = false, limits = false, stress = false;
    double stress_local[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double ncontact = 0.0, nslide = 0.0, nroll = 0.0, ntwist = 0.0;
  };
  Sums begin_sums(int, int);
  inline void add_contact(Sums &, int i, int j, const double *dx, double *forces, double *torquesi,
                          double *torquesj, double factor_lj, double cohesion_energy, bool sliding, bool rolling,
                          bool twisting);
  void end_sums(const Sums &);
  void compute_granular(int, int);
  // inlined into compute_granular's loop (the Contact stays in registers)
  __attribute__((always_inline)) inline void contact_granular(const Params &, Contact &);
  void compute_pkdgrav(int, int);
  RingLMP::PkdgravBatch *batch;    // the pkdgrav law's contacts, a batch at a time (pkdgrav_batch.h)
  bool last_call_of_step();
  bigint counted_step;    // the LAMMPS step whose calls are counted, and how many there were
  int calls_of_step;
};

}    // namespace LAMMPS_NS

#endif
