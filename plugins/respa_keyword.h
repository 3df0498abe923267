/* The rRESPA loop factors fix hill and fix ring/stress take as "respa n1 n2 ...": the PyPI wheel ships no respa.h,
   so a fix cannot ask Respa for them; the fix reads them from its arguments and checks at init that they were given
   exactly when the run style is respa. */
#ifndef RINGLMP_RESPA_KEYWORD_H
#define RINGLMP_RESPA_KEYWORD_H

#include "error.h"
#include "lammps.h"
#include "update.h"
#include "utils.h"

#include <string>
#include <vector>

namespace ringlmp {

// Reads loop factors (integers >= 1) from arg[iarg] on, up to the first word is_keyword(word) accepts or the end;
// returns the index after them. fix: the name in messages, e.g. "Fix hill".
template <class IsKeyword>
int read_respa_loop(LAMMPS_NS::LAMMPS *lmp, const std::string &fix, int narg, char **arg, int iarg,
                    IsKeyword is_keyword, std::vector<int> &loop)
{
  while (iarg < narg && !is_keyword(arg[iarg])) {
    const int factor = LAMMPS_NS::utils::inumeric(FLERR, arg[iarg], false, lmp);
    if (factor < 1) lmp->error->all(FLERR, "{}: respa loop factors must be >= 1, got {}", fix, arg[iarg]);
    loop.push_back(factor);
    iarg++;
  }
  if (loop.empty()) lmp->error->all(FLERR, "{}: keyword respa needs loop factors n1 n2 ...", fix);
  return iarg;
}

// Whether the run uses rRESPA; an error if the loop factors were not given exactly when it does.
inline bool uses_respa(LAMMPS_NS::LAMMPS *lmp, const std::string &fix, const std::vector<int> &loop)
{
  const bool respa = LAMMPS_NS::utils::strmatch(lmp->update->integrate_style, "^respa");
  if (respa && loop.empty())
    lmp->error->all(FLERR, "{} under run_style respa needs the keyword 'respa n1 n2 ...' with the run style's loop "
                    "factors", fix);
  if (!respa && !loop.empty()) lmp->error->all(FLERR, "{}: keyword respa given but run_style is not respa", fix);
  return respa;
}

}  // namespace ringlmp

#endif
