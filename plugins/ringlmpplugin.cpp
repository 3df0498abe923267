/* Registers ringlmp's styles with LAMMPS's PLUGIN package: fix hill, fix ring/stress, pair cohesion/bridge and
 * pair ring/contact. */

#include "lammpsplugin_abi.h"

#include "fix_hill.h"
#include "fix_ring_stress.h"
#include "pair_cohesion_bridge.h"
#include "pair_ring_contact.h"

using namespace LAMMPS_NS;

// The LAMMPS version whose headers the plugin is compiled with: the pip build's wheel, or the site's LAMMPS
// (CMakeLists.txt defines it for a plain-CMake build). LAMMPS only warns when it differs from its own, so the
// marker below lets ringlmp refuse a plugin built for another version (ringlmp.engine.plugin.built_for).
#ifndef RINGLMP_LAMMPS_VERSION
#define RINGLMP_LAMMPS_VERSION "22 Jul 2025"
#endif

static const char *const LAMMPS_ABI_VERSION = RINGLMP_LAMMPS_VERSION;
extern "C" __attribute__((used)) const char ringlmp_built_for_lammps[] =
    "ringlmp-plugin-built-for-LAMMPS: " RINGLMP_LAMMPS_VERSION;

static void *create_fix_hill(void *lmp, int argc, char **argv)
{
  return (void *) new FixHill((LAMMPS *) lmp, argc, argv);
}

static void *create_fix_ring_stress(void *lmp, int argc, char **argv)
{
  return (void *) new FixRingStress((LAMMPS *) lmp, argc, argv);
}

static void *create_pair_cohesion_bridge(void *lmp)
{
  return (void *) new PairCohesionBridge((LAMMPS *) lmp);
}

static void *create_pair_ring_contact(void *lmp)
{
  return (void *) new PairRingContact((LAMMPS *) lmp);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_style = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;

  plugin.version = LAMMPS_ABI_VERSION;
  plugin.style = "fix";
  plugin.name = "hill";
  plugin.info = "Hill's equations of the shearing sheet with an exact epicyclic drift (ringlmp)";
  plugin.author = "ringlmp developers";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &create_fix_hill;
  plugin.handle = handle;
  register_style(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "ring/stress";
  plugin.info = "Interval means of the translational, collisional and gravitational momentum-flux tensors (ringlmp)";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &create_fix_ring_stress;
  register_style(&plugin, lmp);

  plugin.style = "pair";
  plugin.name = "cohesion/bridge";
  plugin.info = "Constant-force granular-bridge cohesion F = c 4 (beta R_eff)^2 while in contact (ringlmp)";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &create_pair_cohesion_bridge;
  register_style(&plugin, lmp);

  plugin.style = "pair";
  plugin.name = "ring/contact";
  plugin.info = "Fused hooke/coeff_restitution + linear_history + rolling sds + twisting sds + bridge cohesion "
                "contacts in one loop (ringlmp)";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &create_pair_ring_contact;
  register_style(&plugin, lmp);
}
