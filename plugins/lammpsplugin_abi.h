/* The LAMMPS plugin registration record, as the PLUGIN package of LAMMPS reads it (the same from 2 Aug 2023
 * to 22 Jul 2025).
 *
 * The PyPI wheels and installed LAMMPS packages ship no lammpsplugin.h, so ringlmp declares the record itself.
 * The layout must match the loader in liblammps.so: ringlmp.engine.runtime.new_lammps checks every style we
 * register with has_style after `plugin load`, and tests/plugins/test_site_lammps.py runs the styles in 2 Aug 2023.
 */
#ifndef RINGLMP_LAMMPSPLUGIN_ABI_H
#define RINGLMP_LAMMPSPLUGIN_ABI_H

extern "C" {
typedef void *(lammpsplugin_factory1)(void *lmp);
typedef void *(lammpsplugin_factory2)(void *lmp, int argc, char **argv);

typedef struct {
  const char *version;    // LAMMPS version string the plugin was built for
  const char *style;      // "pair", "fix", ...
  const char *name;       // style name as used in an input deck
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;    // pair, kspace, command
    lammpsplugin_factory2 *v2;    // fix, compute, region
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
}

#endif
