/* ----------------------------------------------------------------------
   ringlmp: physical facts the plugin shares with ringlmp/physics/constants.py
   (tests/physics/test_constants.py compares each value here with Python's).
------------------------------------------------------------------------- */

#ifndef RINGLMP_PHYSICS_H
#define RINGLMP_PHYSICS_H

namespace RingLMP {

// Keplerian shear of the Hill frame: v_y = -SHEAR_RATE Omega x (LAMMPS axes: V_X = +SHEAR_RATE Omega Y)
constexpr double SHEAR_RATE = 1.5;

// The paper's bridge cohesion (Eq. 10): F_C = 4 c (beta R_eff)^2 [N] for strength c [Pa] and beta R_eff [m]
// (ringlmp/physics/cohesion.py holds the same law; tests/contacts compare the two).
inline double bridge_force(double strength, double beta_reff) { return 4.0 * strength * beta_reff * beta_reff; }

}    // namespace RingLMP

#endif
