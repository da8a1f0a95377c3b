/* ----------------------------------------------------------------------
   USER-SPHGRID plugin entry point: registers the package's styles.

   LAMMPS does not check that a plugin matches the binary it is loaded into,
   so this does: the LAMMPS version and the integer sizes (LAMMPS_SIZES)
   must be those the plugin was compiled against, else nothing is registered
   and a warning says what to rebuild.
------------------------------------------------------------------------- */

#include "lammpsplugin.h"

#include "comm.h"
#include "error.h"
#include "lammps.h"
#include "library.h"
#include "lmptype.h"
#include "version.h"

#include "compute_sphgrid_atom.h"
#include "fix_sphgrid.h"
#include "fix_sphgrid_move.h"
#include "pair_sphgrid.h"

#include <cstring>

using namespace LAMMPS_NS;

// The version this plugin was built for; a test build overrides it to check the refusal.
#ifndef SPHGRID_EXPECTED_LAMMPS_VERSION
#define SPHGRID_EXPECTED_LAMMPS_VERSION LAMMPS_VERSION
#endif

static Pair *pair_creator(LAMMPS *lmp)
{
  return new PairSPHGrid(lmp);
}

static Fix *fix_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHGrid(lmp, argc, argv);
}

static Fix *fix_move_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixSPHGridMove(lmp, argc, argv);
}

static Compute *compute_atom_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeSPHGridAtom(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *ptr, void *handle, void *regfunc)
{
  auto lmp = (LAMMPS *) ptr;
  auto register_plugin = (lammpsplugin_regfunc) regfunc;

  const char *expected = SPHGRID_EXPECTED_LAMMPS_VERSION;
  const bool sizes_ok = lammps_extract_setting(ptr, "bigint") == (int) sizeof(bigint) &&
      lammps_extract_setting(ptr, "tagint") == (int) sizeof(tagint) &&
      lammps_extract_setting(ptr, "imageint") == (int) sizeof(imageint);
  if (strcmp(lmp->version, expected) != 0 || !sizes_ok) {
    if (lmp->comm->me == 0)
      lmp->error->warning(FLERR,
                          "USER-SPHGRID plugin not loaded: it was built for LAMMPS '{}' with "
                          "{}-byte bigint and {}-byte tagint, but this is LAMMPS '{}' with {}-byte "
                          "bigint and {}-byte tagint. Rebuild the plugin against this LAMMPS "
                          "(cmake -D LAMMPS_SOURCE_DIR=<its source tree>)",
                          expected, sizeof(bigint), sizeof(tagint), lmp->version,
                          lammps_extract_setting(ptr, "bigint"),
                          lammps_extract_setting(ptr, "tagint"));
    return;
  }

  lammpsplugin_t plugin;
  plugin.version = LAMMPS_VERSION;
  plugin.author = "USER-SPHGRID developers";
  plugin.handle = handle;

  plugin.style = "pair";
  plugin.name = "sphgrid";
  plugin.info = "USER-SPHGRID weakly compressible SPH pair style";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "sphgrid";
  plugin.info = "USER-SPHGRID state, integrator and time step";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "sphgrid/move";
  plugin.info = "USER-SPHGRID prescribed wall motion, exact under a changing time step";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_move_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "compute";
  plugin.name = "sphgrid/atom";
  plugin.info = "USER-SPHGRID per-particle quantities";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &compute_atom_creator;
  (*register_plugin)(&plugin, lmp);
}
