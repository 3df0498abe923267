/* ----------------------------------------------------------------------
   ringlmp: the pkdgrav contact law (pair_ring_contact.h gives the
   equations) over a batch of contacts at once.

   pair ring/contact gathers the contacts of its neighbour loop into the
   arrays below (one array per quantity, a contact per index), calls
   pkdgrav_batch() and scatters the forces back in the list's order. The
   arithmetic is that of one contact, operation for operation, with every
   branch of the law written as a choice between both outcomes, so that
   the loops have no branch and the compiler can run several contacts per
   instruction; the results are bitwise those of one contact at a time.
   Why: one contact at a time is a chain of dependent square roots,
   divisions and limit branches that leaves the core waiting
   (benchmarks/RESULTS.md, issue 31).
   Units: SI (m, kg, s, N, N m); history as in pair_ring_contact.h.
------------------------------------------------------------------------- */

#ifndef RINGLMP_PKDGRAV_BATCH_H
#define RINGLMP_PKDGRAV_BATCH_H

#include "ringlmp_physics.h"

#include <cmath>

namespace RingLMP {

constexpr int PKDGRAV_BATCH = 32;          // contacts per batch: the arrays stay in the L1 cache
constexpr int PKDGRAV_HISTORY = 10;        // xi 0-2, theta 3-5, psi 6, last normal 7-9
constexpr double PKDGRAV_SMALL_ANGLE_SQ = 1e-6;    // below (1e-3 rad)^2 the spin turn's sine and cosine are series

struct PkdgravBatch {
  // in: the coefficients of every pair in the batch (pair_coeff's; C per sqrt(kg))
  double kn, kt, cn_per_root_mass, ct_per_root_mass, mu, mu_roll, mu_twist, beta, strength;
  // in: separation x_i - x_j [m] and its square, radii [m], reduced mass [kg] (the other one's if frozen),
  // velocities [m/s] and spins [rad/s] of i and j
  double dx[3][PKDGRAV_BATCH], rsq[PKDGRAV_BATCH], ri[PKDGRAV_BATCH], rj[PKDGRAV_BATCH], m_red[PKDGRAV_BATCH];
  double vi[3][PKDGRAV_BATCH], vj[3][PKDGRAV_BATCH], wi[3][PKDGRAV_BATCH], wj[3][PKDGRAV_BATCH];
  // in and out: the contact history
  double history[PKDGRAV_HISTORY][PKDGRAV_BATCH];
  // out: force on i [N], torques on i and j [N m], cohesion energy F_C x overlap [J], limits reached (1 or 0)
  double force[3][PKDGRAV_BATCH], torque_i[3][PKDGRAV_BATCH], torque_j[3][PKDGRAV_BATCH];
  double cohesion_energy[PKDGRAV_BATCH];
  double sliding[PKDGRAV_BATCH], rolling[PKDGRAV_BATCH], twisting[PKDGRAV_BATCH];
  // between the two passes: the distance [m], its inverse and the unit normal, the turn from the last normal (its cosine and
  // 1 / (1 + cosine)), the mean normal (the spin turn's axis), the spin turn's angle, sine and cosine
  double d[PKDGRAV_BATCH], inv_d[PKDGRAV_BATCH], n[3][PKDGRAV_BATCH], turn_cosine[PKDGRAV_BATCH], inv_one_plus[PKDGRAV_BATCH];
  double axis[3][PKDGRAV_BATCH], angle[PKDGRAV_BATCH], sine[PKDGRAV_BATCH], cosine[PKDGRAV_BATCH];
};

namespace batch_detail {

inline double choose(bool condition, double if_true, double if_false)
{
  return condition ? if_true : if_false;
}

// Rodrigues about the unit vector a (right-handed), v in and out as three scalars
inline void rotate_about(double &v0, double &v1, double &v2, const double a[3], double sine, double cosine)
{
  const double along = v0 * a[0] + v1 * a[1] + v2 * a[2];
  const double across[3] = {a[1] * v2 - a[2] * v1, a[2] * v0 - a[0] * v2, a[0] * v1 - a[1] * v0};
  const double r0 = a[0] * along + (v0 - a[0] * along) * cosine + across[0] * sine;
  const double r1 = a[1] * along + (v1 - a[1] * along) * cosine + across[1] * sine;
  const double r2 = a[2] * along + (v2 - a[2] * along) * cosine + across[2] * sine;
  v0 = r0;
  v1 = r1;
  v2 = r2;
}

// the rotation taking unit a onto unit b, given turn = a x b, cosine = a . b, inv = 1 / (1 + cosine)
inline void turn_with(double &v0, double &v1, double &v2, const double turn[3], double cosine, double inv)
{
  const double across[3] = {turn[1] * v2 - turn[2] * v1, turn[2] * v0 - turn[0] * v2, turn[0] * v1 - turn[1] * v0};
  const double along = (turn[0] * v0 + turn[1] * v1 + turn[2] * v2) * inv;
  const double r0 = cosine * v0 + across[0] + along * turn[0];
  const double r1 = cosine * v1 + across[1] + along * turn[1];
  const double r2 = cosine * v2 + across[2] + along * turn[2];
  v0 = r0;
  v1 = r1;
  v2 = r2;
}

}    // namespace batch_detail

// Each contact's geometry (distance, normal, the turn from the last normal, the mean normal) and the angle by
// which the springs turn with the pair's mean spin about the mean normal, with its sine and cosine as series below
// PKDGRAV_SMALL_ANGLE_SQ; the caller takes sin and cos of the larger angles. Returns how many are not small.
__attribute__((always_inline)) inline int pkdgrav_spin_turn(PkdgravBatch &b, int count, double dt)
{
  double large = 0.0;
#pragma GCC ivdep
  for (int k = 0; k < count; k++) {
    const double d = std::sqrt(b.rsq[k]);
    const double inv_d = 1.0 / d;
    const double n[3] = {-b.dx[0][k] * inv_d, -b.dx[1][k] * inv_d, -b.dx[2][k] * inv_d};    // i towards j
    const double last[3] = {b.history[7][k], b.history[8][k], b.history[9][k]};
    const double cosine = n[0] * last[0] + n[1] * last[1] + n[2] * last[2];
    const double inv_one_plus = 1.0 / (1.0 + cosine);
    const double inv = std::sqrt(0.5 * inv_one_plus);    // 1 / |last normal + n|
    const double axis[3] = {(last[0] + n[0]) * inv, (last[1] + n[1]) * inv, (last[2] + n[2]) * inv};
    const double w_sum[3] = {b.wi[0][k] + b.wj[0][k], b.wi[1][k] + b.wj[1][k], b.wi[2][k] + b.wj[2][k]};
    const double angle = 0.5 * dt * (w_sum[0] * axis[0] + w_sum[1] * axis[1] + w_sum[2] * axis[2]);
    const double angle_sq = angle * angle;
    b.d[k] = d;
    b.inv_d[k] = inv_d;
    for (int a = 0; a < 3; a++) {
      b.n[a][k] = n[a];
      b.axis[a][k] = axis[a];
    }
    b.turn_cosine[k] = cosine;
    b.inv_one_plus[k] = inv_one_plus;
    b.angle[k] = angle;
    b.sine[k] = angle * (1.0 - angle_sq * (1.0 / 6.0));
    b.cosine[k] = 1.0 - angle_sq * (0.5 - angle_sq * (1.0 / 24.0));
    large += angle_sq < PKDGRAV_SMALL_ANGLE_SQ ? 0.0 : 1.0;
  }
  return static_cast<int>(large);
}

// Forces, torques and the history's new state of each contact (pkdgrav_spin_turn first). ADVANCE: a step of the
// dynamics (the history moves); without it (LAMMPS's setup) the history is read only.
template <bool ADVANCE>
__attribute__((always_inline)) inline void pkdgrav_contacts(PkdgravBatch &b, int count, double dt)
{
  using batch_detail::choose;
#pragma GCC ivdep
  for (int k = 0; k < count; k++) {
    const double ri = b.ri[k], rj = b.rj[k], rsq = b.rsq[k];
    const double d = b.d[k], inv_d = b.inv_d[k];
    const bool equal = ri == rj;
    const double li_unequal = (ri * ri - rj * rj + rsq) * (0.5 * inv_d);
    const double li = choose(equal, 0.5 * d, li_unequal);
    const double lj = choose(equal, 0.5 * d, d - li_unequal);
    const double reduced_radius = choose(equal, 0.5 * ri, ri * rj / (ri + rj));
    const double overlap = ri + rj - d;
    const double n[3] = {b.n[0][k], b.n[1][k], b.n[2][k]};
    const double wi[3] = {b.wi[0][k], b.wi[1][k], b.wi[2][k]};
    const double wj[3] = {b.wj[0][k], b.wj[1][k], b.wj[2][k]};

    // contact-point velocity of j relative to i: v_j - v_i - (l_i w_i + l_j w_j) x n
    const double lw[3] = {li * wi[0] + lj * wj[0], li * wi[1] + lj * wj[1], li * wi[2] + lj * wj[2]};
    const double lw_cross_n[3] = {lw[1] * n[2] - lw[2] * n[1], lw[2] * n[0] - lw[0] * n[2],
                                  lw[0] * n[1] - lw[1] * n[0]};
    double u[3];
    for (int a = 0; a < 3; a++) u[a] = b.vj[a][k] - b.vi[a][k] - lw_cross_n[a];
    const double un_mag = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    const double un[3] = {un_mag * n[0], un_mag * n[1], un_mag * n[2]};
    const double ut[3] = {u[0] - un[0], u[1] - un[1], u[2] - un[2]};

    const double root_mass = std::sqrt(b.m_red[k]);
    const double kn = b.kn, kt = b.kt, mu = b.mu;
    const double cn = b.cn_per_root_mass * root_mass;
    const double ct = b.ct_per_root_mass * root_mass;
    const double lever = b.beta * reduced_radius;
    const double lever_sq = lever * lever;
    const double kr = kn * lever_sq, cr = cn * lever_sq;
    const double kq = kt * (2.0 * lever_sq), cq = ct * (2.0 * lever_sq);
    const double w_rel[3] = {wj[0] - wi[0], wj[1] - wi[1], wj[2] - wi[2]};
    const double twist_rate = n[0] * w_rel[0] + n[1] * w_rel[1] + n[2] * w_rel[2];
    double w_roll[3];
    {    // unequal spheres: the rolling rate's (l_j - l_i)/(2 l_i l_j) n x u
      const double n_cross_u[3] = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
      const double unequal = 0.5 * (lj - li) / (li * lj);
      for (int a = 0; a < 3; a++) {
        const double rate = w_rel[a] - twist_rate * n[a];
        w_roll[a] = choose(equal, rate, rate + unequal * n_cross_u[a]);
      }
    }

    double shear[3] = {b.history[0][k], b.history[1][k], b.history[2][k]};
    double roll[3] = {b.history[3][k], b.history[4][k], b.history[5][k]};
    double twist = b.history[6][k];
    if constexpr (ADVANCE) {
      // carry the springs with the pair: about the mean normal by the mean spin, then from the last normal to n
      const double last[3] = {b.history[7][k], b.history[8][k], b.history[9][k]};
      const bool carried = last[0] * last[0] + last[1] * last[1] + last[2] * last[2] != 0.0;
      const double cosine = b.turn_cosine[k], inv_one_plus = b.inv_one_plus[k];
      const double axis[3] = {b.axis[0][k], b.axis[1][k], b.axis[2][k]};
      const bool spun = b.angle[k] != 0.0;
      double s[3] = {shear[0], shear[1], shear[2]}, r[3] = {roll[0], roll[1], roll[2]};
      batch_detail::rotate_about(s[0], s[1], s[2], axis, b.sine[k], b.cosine[k]);
      batch_detail::rotate_about(r[0], r[1], r[2], axis, b.sine[k], b.cosine[k]);
      for (int a = 0; a < 3; a++) {
        s[a] = choose(spun, s[a], shear[a]);
        r[a] = choose(spun, r[a], roll[a]);
      }
      // (last normal x n): the rotation that takes the last normal onto n, without angles
      const double turn[3] = {last[1] * n[2] - last[2] * n[1], last[2] * n[0] - last[0] * n[2],
                              last[0] * n[1] - last[1] * n[0]};
      const bool turned = turn[0] * turn[0] + turn[1] * turn[1] + turn[2] * turn[2] != 0.0;
      double st[3] = {s[0], s[1], s[2]}, rt[3] = {r[0], r[1], r[2]};
      batch_detail::turn_with(st[0], st[1], st[2], turn, cosine, inv_one_plus);
      batch_detail::turn_with(rt[0], rt[1], rt[2], turn, cosine, inv_one_plus);
      for (int a = 0; a < 3; a++) {
        shear[a] = choose(carried, choose(turned, st[a], s[a]), shear[a]) + ut[a] * dt;
        roll[a] = choose(carried, choose(turned, rt[a], r[a]), roll[a]) + w_roll[a] * dt;
      }
      twist += twist_rate * dt;
    }

    double fn[3], ft[3];
    for (int a = 0; a < 3; a++) {
      fn[a] = -(kn * overlap) * n[a] + cn * un[a];
      ft[a] = kt * shear[a] + ct * ut[a];
    }
    const double normal_sq = fn[0] * fn[0] + fn[1] * fn[1] + fn[2] * fn[2];    // N^2: limits compare squares
    const double normal = std::sqrt(normal_sq);

    // sliding: the spring is zeroed and the friction is the dashpot, at most mu_s N, along the slip
    const bool sliding = normal_sq * mu * mu < ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2];
    {
      const double ut_mag = std::sqrt(ut[0] * ut[0] + ut[1] * ut[1] + ut[2] * ut[2]);
      const double friction_limit = normal * mu, dashpot = ct * ut_mag;
      const double friction = friction_limit < dashpot ? friction_limit : dashpot;
      const double scale = choose(ut_mag != 0.0, friction / ut_mag, 0.0);
      for (int a = 0; a < 3; a++) {
        ft[a] = choose(sliding, ut[a] * scale, ft[a]);
        if constexpr (ADVANCE) shear[a] = choose(sliding, 0.0, shear[a]);
      }
    }

    // rolling: past mu_r beta R N the torque is the limit along the spring, which keeps last step's angle
    const double roll_limit_per_n = b.mu_roll * lever;
    double m_roll[3] = {kr * roll[0], kr * roll[1], kr * roll[2]};
    const double m_roll_sq = m_roll[0] * m_roll[0] + m_roll[1] * m_roll[1] + m_roll[2] * m_roll[2];
    const bool rolling = m_roll_sq > roll_limit_per_n * roll_limit_per_n * normal_sq;
    {
      const double scale = roll_limit_per_n * normal / std::sqrt(m_roll_sq);
      for (int a = 0; a < 3; a++) {
        m_roll[a] = choose(rolling, m_roll[a] * scale, m_roll[a] + cr * w_roll[a]);
        if constexpr (ADVANCE) roll[a] = choose(rolling, roll[a] - w_roll[a] * dt, roll[a]);
      }
    }

    // twisting: the same with the limit mu_t beta R mu_s N
    const double twist_limit_per_n = b.mu_twist * lever * mu;
    const double m_twist_spring = kq * twist;
    const bool twisting = m_twist_spring * m_twist_spring > twist_limit_per_n * twist_limit_per_n * normal_sq;
    const double limit = twist_limit_per_n * normal;
    const double m_twist = choose(twisting, choose(m_twist_spring > 0.0, limit, -limit), m_twist_spring + cq * twist_rate);
    if constexpr (ADVANCE) twist = choose(twisting, twist - twist_rate * dt, twist);

    // cohesion, after the limits: c 4 (beta R)^2 towards j
    const double fcohesion = bridge_force(b.strength, lever);
    for (int a = 0; a < 3; a++) b.force[a][k] = fn[a] + fcohesion * n[a] + ft[a];
    b.cohesion_energy[k] = fcohesion * overlap;

    const double n_cross_ft[3] = {n[1] * ft[2] - n[2] * ft[1], n[2] * ft[0] - n[0] * ft[2],
                                  n[0] * ft[1] - n[1] * ft[0]};
    for (int a = 0; a < 3; a++) {
      const double spin_torque = m_roll[a] + m_twist * n[a];
      b.torque_i[a][k] = li * n_cross_ft[a] + spin_torque;
      b.torque_j[a][k] = lj * n_cross_ft[a] - spin_torque;
    }
    b.sliding[k] = sliding ? 1.0 : 0.0;
    b.rolling[k] = rolling ? 1.0 : 0.0;
    b.twisting[k] = twisting ? 1.0 : 0.0;

    if constexpr (ADVANCE) {
      for (int a = 0; a < 3; a++) {
        b.history[a][k] = shear[a];
        b.history[3 + a][k] = roll[a];
        b.history[7 + a][k] = n[a];
      }
      b.history[6][k] = twist;
    }
  }
}

// The whole batch: the spin turn, sin and cos of its larger angles, then the contacts (pkdgrav_batch.cpp: with
// AVX2 where the CPU has it, four contacts per instruction instead of two; the same values, no FMA).
void pkdgrav_batch(PkdgravBatch &b, int count, double dt, bool advance);

}    // namespace RingLMP

#endif
