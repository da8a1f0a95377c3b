/* ----------------------------------------------------------------------
   USER-SPHGRID: Adami, Hu & Adams walls (see sphgrid_walls.h)
------------------------------------------------------------------------- */

#include "sphgrid_walls.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "neigh_list.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace SPHGrid;

Walls::Walls(LAMMPS *lmp) : Pointers(lmp), group(-1), bit(0), sum(nullptr), vwall(nullptr), nmax(0) {}

Walls::~Walls()
{
  memory->destroy(sum);
  memory->destroy(vwall);
}

void Walls::init(int fluid_groupbit)
{
  if (!on()) {
    group = -1;
    bit = 0;
    return;
  }
  group = lmp->group->find(settings.group);
  if (group < 0)
    error->all(FLERR, "pair_style sphgrid wall group '{}' does not exist: define it with the "
               "group command before the run", settings.group);
  bit = lmp->group->bitmask[group];
  bigint overlap = 0, local = 0;
  for (int i = 0; i < atom->nlocal; i++)
    if ((atom->mask[i] & bit) && (atom->mask[i] & fluid_groupbit)) local++;
  MPI_Allreduce(&local, &overlap, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (overlap && comm->me == 0)
    error->warning(FLERR, "pair sphgrid: {} particles of wall group '{}' are also in the group of "
                   "fix sphgrid and are integrated as fluid", overlap, settings.group);
}

void Walls::grow(int n)
{
  nmax = n;
  memory->destroy(sum);
  memory->destroy(vwall);
  memory->create(sum, nmax, NSUM, "pair:wallsum");
  memory->create(vwall, nmax, 3, "pair:vwall");
}

const double *Walls::colours(int &stride) const
{
  stride = NSUM;
  return sum ? &sum[0][0] : nullptr;
}

void Walls::sums(const Model &model, NeighList *list, const double *rho, const double *p, const double *h)
{
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < NSUM; k++) sum[i][k] = 0.0;
  model.kernel.dispatch([&](auto dim, auto shape) {
    sum_pairs<decltype(dim)::value, decltype(shape)>(model, list, rho, p, h);
  });
}

// the wall-fluid pairs of the list (scalar: few of the pairs are wall-fluid ones)
template <int DIM, class SHAPE>
void Walls::sum_pairs(const Model &model, NeighList *list, const double *rho, const double *p, const double *h)
{
  using KE = KernelEval<DIM, SHAPE>;
  const double kappa = SHAPE::kappa;
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const double *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const std::vector<Material> &mat = model.material;

  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const bool wi = mask[i] & bit;
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const bool wj = mask[j] & bit;
      if (wi == wj) continue;    // only wall-fluid pairs
      const int w = wi ? i : j, fl = wi ? j : i;
      const double dx = x[w][0] - x[fl][0], dy = x[w][1] - x[fl][1], dz = x[w][2] - x[fl][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double hbar = 0.5 * (h[i] + h[j]);
      const double supp = kappa * hbar;
      if (rsq >= supp * supp) continue;
      const double W = KE::w(sqrt(rsq), 1.0 / hbar);
      // the fluid particle's wall colour, sum_w V_w W_fw (column 0 of a fluid particle)
      if (newton_pair || fl < nlocal) sum[fl][0] += (rmass ? rmass[w] : mass[type[w]]) / mat[type[w]].rho0 * W;
      if (!(newton_pair || w < nlocal)) continue;
      double *s = sum[w];
      s[0] += W;
      s[1] += p[fl] * W;
      s[2] += rho[fl] * dx * W;
      s[3] += rho[fl] * dy * W;
      s[4] += rho[fl] * dz * W;
      s[5] += v[fl][0] * W;
      s[6] += v[fl][1] * W;
      s[7] += v[fl][2] * W;
    }
  }
}

void Walls::state(const Model &model, double *rho, double *p)
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask, *type = atom->type;
  double **v = atom->v;
  const double *const accel = settings.accel;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & bit)) continue;
    const double *s = sum[i];
    const Material &m = model.material[type[i]];
    if (s[0] > 0.0) {
      // (g - a_w) . sum_f rho_f r_wf W_wf; the wall's own acceleration is taken as zero
      const double gdot = accel[0] * s[2] + accel[1] * s[3] + accel[2] * s[4];
      p[i] = (s[1] + gdot) / s[0];
      rho[i] = m.density(p[i]);
      if (!(rho[i] > 0.0 && std::isfinite(rho[i]))) {    // beyond the equation of state: no wall suction
        p[i] = m.pressure(m.rho0);
        rho[i] = m.rho0;
      }
      for (int k = 0; k < 3; k++) vwall[i][k] = 2.0 * v[i][k] - s[5 + k] / s[0];
    } else {
      rho[i] = m.rho0;
      p[i] = m.pressure(m.rho0);
      for (int k = 0; k < 3; k++) vwall[i][k] = v[i][k];
    }
  }
}

void Walls::columns(Columns &columns, const Model &model, const double *rho, double *p, bool artificial,
                    bool one_mass)
{
  const int nall = atom->nlocal + atom->nghost;
  const int *mask = atom->mask;
  for (int i = 0; i < nall; i++) {
    if (!(mask[i] & bit)) continue;
    columns.density_columns(i, i + 1, false, model, rho, p, artificial, one_mass);
    if (settings.mode == NOSLIP)
      for (int k = 0; k < 3; k++) columns.col[Columns::CVVX + k][i] = vwall[i][k];
  }
}

int Walls::pack_sums(int first, int n, double *buf) const
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < NSUM; k++) buf[m++] = sum[i][k];
  return m;
}

void Walls::unpack_sums(int n, const int *list, const double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < NSUM; c++) sum[list[k]][c] += buf[m++];
}

int Walls::pack_state(int n, const int *list, const double *rho, const double *p, double *buf) const
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    buf[m++] = rho[j];
    buf[m++] = p[j];
    buf[m++] = vwall[j][0];
    buf[m++] = vwall[j][1];
    buf[m++] = vwall[j][2];
  }
  return m;
}

void Walls::unpack_state(int first, int n, double *rho, double *p, const double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    rho[i] = buf[m++];
    p[i] = buf[m++];
    vwall[i][0] = buf[m++];
    vwall[i][1] = buf[m++];
    vwall[i][2] = buf[m++];
  }
}

double Walls::memory_usage() const
{
  return sum ? (double) (NSUM + 3) * nmax * sizeof(double) : 0.0;
}
