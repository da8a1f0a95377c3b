/* ----------------------------------------------------------------------
   USER-SPHGRID: compute sphgrid/atom

   rho, drho, p, h: the state fix sphgrid holds.
   neighbors: the particles j != i within the pair support, r_ij < kappa hbar,
     counted on the very neighbour list pair sphgrid used for its last force
     evaluation, with the same support test.
   wsum: sum_j W(r_ij, hbar) over those pairs plus the self term W(0, h_i)
     (the Shepard sum; times the particle volume it is 1 in the interior).
------------------------------------------------------------------------- */

#include "compute_sphgrid_atom.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_sphgrid.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair.h"
#include "sphgrid_model.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

ComputeSPHGridAtom::ComputeSPHGridAtom(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), need_pairs(false), nmax(0), vec(nullptr), arr(nullptr),
    pairsum(nullptr), pair(nullptr), model(nullptr), fix(nullptr)
{
  if (narg < 4)
    error->all(FLERR, "Illegal compute sphgrid/atom command: name one or more of rho, drho, p, h, "
                      "neighbors, wsum");
  for (int iarg = 3; iarg < narg; iarg++) {
    const std::string v = arg[iarg];
    if (v == "rho") values.push_back(RHO);
    else if (v == "drho") values.push_back(DRHO);
    else if (v == "p") values.push_back(PRESSURE);
    else if (v == "h") values.push_back(H);
    else if (v == "neighbors") values.push_back(NEIGHBORS);
    else if (v == "wsum") values.push_back(WSUM);
    else
      error->all(FLERR, "Unknown compute sphgrid/atom value '{}': use rho, drho, p, h, neighbors "
                 "or wsum", v);
    if (values.back() == NEIGHBORS || values.back() == WSUM) need_pairs = true;
  }
  peratom_flag = 1;
  size_peratom_cols = values.size() == 1 ? 0 : values.size();
  comm_reverse = 2;
}

ComputeSPHGridAtom::~ComputeSPHGridAtom()
{
  memory->destroy(vec);
  memory->destroy(arr);
  memory->destroy(pairsum);
}

/* ---------------------------------------------------------------------- */

void ComputeSPHGridAtom::init()
{
  pair = force->pair_match("sphgrid", 1, 0);
  int dim = 0;
  model = pair ? (const SPHGrid::Model *) pair->extract(SPHGrid::MODEL_EXTRACT, dim) : nullptr;
  if (!model) error->all(FLERR, "compute sphgrid/atom needs pair_style sphgrid");
  auto fixes = modify->get_fix_by_style("^sphgrid$");
  if (fixes.size() != 1) error->all(FLERR, "compute sphgrid/atom needs one fix sphgrid");
  fix = dynamic_cast<FixSPHGrid *>(fixes[0]);
}

/* ---------------------------------------------------------------------- */

void ComputeSPHGridAtom::compute_peratom()
{
  invoked_peratom = update->ntimestep;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(vec);
    memory->destroy(arr);
    memory->destroy(pairsum);
    if (size_peratom_cols == 0) {
      memory->create(vec, nmax, "sphgrid/atom:vector");
      vector_atom = vec;
    } else {
      memory->create(arr, nmax, size_peratom_cols, "sphgrid/atom:array");
      array_atom = arr;
    }
    memory->create(pairsum, nmax, 2, "sphgrid/atom:pairsum");
  }

  if (need_pairs) {
    if (!pair->list)
      error->all(FLERR, "compute sphgrid/atom neighbors/wsum needs a run (the pair's neighbor list)");
    sum_pairs();
  }

  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const double *rho = fix->rho(), *drho = fix->drho(), *p = fix->pressure(), *h = fix->h();
  for (size_t c = 0; c < values.size(); c++) {
    for (int i = 0; i < nlocal; i++) {
      double value = 0.0;
      if (mask[i] & groupbit) {
        switch (values[c]) {
          case RHO: value = rho[i]; break;
          case DRHO: value = drho[i]; break;
          case PRESSURE: value = p[i]; break;
          case H: value = h[i]; break;
          case NEIGHBORS: value = pairsum[i][0]; break;
          case WSUM: value = pairsum[i][1]; break;
        }
      }
      if (size_peratom_cols == 0) vec[i] = value;
      else arr[i][c] = value;
    }
  }
}

/* ---------------------------------------------------------------------- */

void ComputeSPHGridAtom::sum_pairs()
{
  const SPHGrid::Kernel &kern = model->kernel;
  const double kappa = kern.support();
  double **x = atom->x;
  const double *h = fix->h();
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int newton_pair = force->newton_pair;
  NeighList *list = pair->list;

  for (int i = 0; i < nall; i++) pairsum[i][0] = pairsum[i][1] = 0.0;
  for (int i = 0; i < nlocal; i++) pairsum[i][1] = kern.value(0.0, h[i]);

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double hbar = 0.5 * (h[i] + h[j]);
      if (rsq >= kappa * hbar * kappa * hbar) continue;
      const double w = kern.value(sqrt(rsq), hbar);
      pairsum[i][0] += 1.0;
      pairsum[i][1] += w;
      if (newton_pair || j < nlocal) {
        pairsum[j][0] += 1.0;
        pairsum[j][1] += w;
      }
    }
  }
  if (newton_pair) comm->reverse_comm(this, 2);
}

int ComputeSPHGridAtom::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = pairsum[i][0];
    buf[m++] = pairsum[i][1];
  }
  return m;
}

void ComputeSPHGridAtom::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++) {
    pairsum[list[k]][0] += buf[m++];
    pairsum[list[k]][1] += buf[m++];
  }
}

double ComputeSPHGridAtom::memory_usage()
{
  return (double) nmax * (values.size() + 2) * sizeof(double);
}
