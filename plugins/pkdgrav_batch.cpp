/* ----------------------------------------------------------------------
   ringlmp: the pkdgrav law's batch (pkdgrav_batch.h), compiled twice on
   x86-64: for the baseline instruction set and for AVX2 (without FMA, so
   every value is the baseline's), chosen once from the CPU at run time.
------------------------------------------------------------------------- */

#include "pkdgrav_batch.h"

#include <cmath>

namespace RingLMP {
namespace {

__attribute__((always_inline)) inline void whole_batch(PkdgravBatch &b, int count, double dt, bool advance)
{
  if (pkdgrav_spin_turn(b, count, dt) > 0) {
    for (int k = 0; k < count; k++) {
      const double angle = b.angle[k];
      if (!(angle * angle < PKDGRAV_SMALL_ANGLE_SQ)) {
        b.sine[k] = std::sin(angle);
        b.cosine[k] = std::cos(angle);
      }
    }
  }
  if (advance) pkdgrav_contacts<true>(b, count, dt);
  else pkdgrav_contacts<false>(b, count, dt);
}

void baseline_batch(PkdgravBatch &b, int count, double dt, bool advance)
{
  whole_batch(b, count, dt, advance);
}

#if defined(__x86_64__)
__attribute__((target("avx2"))) void avx2_batch(PkdgravBatch &b, int count, double dt, bool advance)
{
  whole_batch(b, count, dt, advance);
}

bool cpu_has_avx2()
{
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
}
#endif

}    // namespace

void pkdgrav_batch(PkdgravBatch &b, int count, double dt, bool advance)
{
#if defined(__x86_64__)
  static const bool avx2 = cpu_has_avx2();
  if (avx2) {
    avx2_batch(b, count, dt, advance);
    return;
  }
#endif
  baseline_batch(b, count, dt, advance);
}

}    // namespace RingLMP
