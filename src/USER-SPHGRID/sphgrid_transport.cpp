/* ----------------------------------------------------------------------
   USER-SPHGRID: the transport-velocity formulation (see sphgrid_transport.h);
   its sums are in the force loop (sphgrid_loops.cpp, eval_forces)
------------------------------------------------------------------------- */

#include "sphgrid_transport.h"

#include "atom.h"
#include "force.h"

using namespace LAMMPS_NS;
using namespace SPHGrid;

Transport::Transport(LAMMPS *lmp) : Pointers(lmp), sums(lmp, "pair:transport", 3) {}

Transport::~Transport() = default;

void Transport::finish(const Model &model, int nlocal, int nall, int dim, int groupbit, int wallbit,
                       double dt, double *us, int stride)
{
  const int *mask = atom->mask, *type = atom->type;
  const double *rmass = atom->rmass, *mass = atom->mass;
  double *const *s = sums.col();
  // the sums are m_i a_b / (p_b ftm2v): a_b = p_b ftm2v sum / m_i, p_b = P rho0 c0^2
  const double scale = 0.5 * dt * settings.pb * force->ftm2v;
  for (int i = 0; i < nlocal; i++) {
    const bool moved = (mask[i] & groupbit) && !(wallbit && (mask[i] & wallbit));
    const Material &mat = model.material[type[i]];
    const double f = moved ? scale * mat.rho0 * mat.c0 * mat.c0 / (rmass ? rmass[i] : mass[type[i]]) : 0.0;
    double *u = us + stride * i;
    for (int k = 0; k < stride; k++) u[k] = 0.0;
    for (int k = 0; k < dim; k++) u[k] = f * s[k][i];
  }
  sums.clear(nall, dim);
}
