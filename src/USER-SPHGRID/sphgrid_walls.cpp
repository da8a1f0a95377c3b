/* ----------------------------------------------------------------------
   USER-SPHGRID: Adami, Hu & Adams walls (see sphgrid_walls.h)
------------------------------------------------------------------------- */

#include "sphgrid_walls.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "neigh_list.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace SPHGrid;

static constexpr double BIG = 1.0e300;

Walls::Walls(LAMMPS *lmp) :
    Pointers(lmp), group(-1), bit(0), sum(nullptr), vwall(nullptr), colour(nullptr), nmax(0)
{
}

Walls::~Walls()
{
  memory->destroy(sum);
  memory->destroy(vwall);
  memory->destroy(colour);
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
  memory->destroy(colour);
  memory->create(colour, nmax, "pair:wallcolour");
  for (int i = 0; i < nmax; i++) colour[i] = 0.0;
}

const double *Walls::colours() const
{
  return colour;
}

/* ----------------------------------------------------------------------
   The wall-fluid pairs of the half list, in the list's order, so that the
   passes below sum in the same order as a walk of the whole list would.
   They are a few of the list's pairs (the fluid within a support of a
   wall), and the mask test of every pair of the list stays here, once per
   build of the list, out of the per-step passes.
------------------------------------------------------------------------- */

void Walls::find_pairs(NeighList *list)
{
  const int *mask = atom->mask;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  pair_wall.clear();
  pair_fluid.clear();
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = ilist[ii];
    const bool wi = mask[i] & bit;
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (wi == (bool) (mask[j] & bit)) continue;    // only wall-fluid pairs
      pair_wall.push_back(wi ? i : j);
      pair_fluid.push_back(wi ? j : i);
    }
  }
  wall_index.clear();
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++)
    if (mask[i] & bit) wall_index.push_back(i);
}

void Walls::sums(const Model &model, const double *rho, const double *p, const double *h)
{
  const int nall = atom->nlocal + atom->nghost;
  if (nall > 0) memset(colour, 0, sizeof(double) * nall);
  for (const int i : wall_index)
    for (int k = 0; k < NSUM; k++) sum[i][k] = 0.0;
  model.kernel.dispatch([&](auto dim, auto shape) {
    if (model.uniform_h()) sum_pairs<decltype(dim)::value, decltype(shape), true>(model, rho, p, h);
    else sum_pairs<decltype(dim)::value, decltype(shape), false>(model, rho, p, h);
  });
}

// the wall-fluid pairs (scalar: few of the pairs are wall-fluid ones); with
// UNIFORM every h is h_max, and hbar = (h_w + h_f)/2 = h_max exactly
template <int DIM, class SHAPE, bool UNIFORM>
void Walls::sum_pairs(const Model &model, const double *rho, const double *p, const double *h)
{
  using KE = KernelEval<DIM, SHAPE>;
  const double kappa = SHAPE::kappa;
  double **x = atom->x, **v = atom->v;
  const double *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const std::vector<Material> &mat = model.material;
  // a wall particle's volume m / rho0, per type unless masses are per atom
  std::vector<double> volume_type(atom->ntypes + 1, 0.0);
  if (!rmass)
    for (int t = 1; t <= atom->ntypes; t++) volume_type[t] = mass[t] / mat[t].rho0;
  const double hbar_u = model.h_max, hinv_u = 1.0 / hbar_u, supp_u = kappa * hbar_u;

  const int npairs = (int) pair_wall.size();
  for (int q = 0; q < npairs; q++) {
    const int w = pair_wall[q], fl = pair_fluid[q];
    const double dx = x[w][0] - x[fl][0], dy = x[w][1] - x[fl][1], dz = x[w][2] - x[fl][2];
    const double rsq = dx * dx + dy * dy + dz * dz;
    const double hbar = UNIFORM ? hbar_u : 0.5 * (h[w] + h[fl]);
    const double supp = UNIFORM ? supp_u : kappa * hbar;
    if (rsq >= supp * supp) continue;
    const double W = KE::w(sqrt(rsq), UNIFORM ? hinv_u : 1.0 / hbar);
    // the fluid particle's wall colour, sum_w V_w W_fw
    if (newton_pair || fl < nlocal)
      colour[fl] += (rmass ? rmass[w] / mat[type[w]].rho0 : volume_type[type[w]]) * W;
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

/* ----------------------------------------------------------------------
   The wall thickness check, at the set-up of each run (before sums(),
   whose columns it borrows). A wall must hold the whole support of the
   fluid particles next to it: where it is thinner, the kernel sums of a
   fluid particle are cut off behind the wall (its density, its pressure
   gradient and the wall pressure of eq. 27 miss that part), and fluid on the
   far side of a thin wall interacts with it through the wall.

   Per fluid particle f with wall neighbours (0 < c_w <= WALL_INSIDE):
   1. the direction into the wall, g = m / |m| with
        m = sum_w V_w W_fw (x_w - x_f),
      the kernel-weighted offset of its wall neighbours (normal to a flat
      wall, along the bisector in a corner). Where |m| < 0.05 s c_w (a
      particle midway between two walls) g is not defined and f is skipped.
      So is a particle whose wall colour is below COLOUR_MIN = 1e-6: its
      support only touches the wall at its edge (on a lattice whose support
      is a whole number of spacings the fluid and wall particles of a corner
      are exactly kappa hbar apart, W = 0 up to round-off, and the bisector
      of two such touches has D = rc / sqrt(2)). Nothing of its kernel can be
      cut off: a wall layer it misses lies deeper still, outside its support;
      the particles nearer the wall, whose colour is larger, are checked.
   2. the deepest wall neighbour along g, D = max_w (x_w - x_f) . g over the
      wall particles inside f's support, r_fw < kappa hbar = rc; s_w =
      (m_w / rho0_w)^(1/d) is the wall's particle spacing.
   A wall particle stands for its volume, to s/2 beyond its centre. If the
   wall went on behind the deepest neighbour, its next layer at D + s would
   be outside the support: D + s >= rc. The check is
        D + 1.25 s >= rc   (for some w; else an ERROR),
   i.e. a missing layer is allowed only within s/4 of the edge of the support,
   where for h >= s every kernel of the package is below 0.4 % of its value at
   r = 0 (cubic 0.39 %, Wendland C2 0.11 %, C4 and quintic < 0.01 %: they
   vanish as (1 - r/rc)^3 or faster), and the slack absorbs a lattice offset
   between the fluid and the wall columns. It reads only the wall side of
   f: a free surface or a corner of the fluid (the dam break's column) does
   not trip it, whereas a Shepard-sum deficit would. A flat wall of n layers
   with the fluid one spacing from it passes iff n >= rc / s - 1.25; the
   examples' ceil(kappa h / s) + 1 layers pass with a layer to spare.
------------------------------------------------------------------------- */

static constexpr double DIRECTION_MIN = 0.05;    // |m| / (s c_w) below which g is undefined
static constexpr double LAYER_SLACK = 0.25;      // a missing layer allowed within s/4 of rc
static constexpr double COLOUR_MIN = 1.0e-6;     // a wall colour below this only touches the wall

void Walls::moments(const Model &model, const double *h)
{
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < NSUM; k++) sum[i][k] = 0.0;
  model.kernel.dispatch([&](auto dim, auto shape) {
    moment_pairs<decltype(dim)::value, decltype(shape)>(model, h);
  });
}

// body(w, fl, d, rsq, hbar, rc) for the wall-fluid pairs inside their
// support whose fluid particle this rank sums for (d = x_w - x_fl)
template <class BODY> void Walls::wall_fluid_pairs(const double *h, double kappa, BODY &&body)
{
  double **x = atom->x;
  const int nlocal = atom->nlocal, newton_pair = force->newton_pair;
  const int npairs = (int) pair_wall.size();
  for (int q = 0; q < npairs; q++) {
    const int w = pair_wall[q], fl = pair_fluid[q];
    if (!(newton_pair || fl < nlocal)) continue;
    const double d[3] = {x[w][0] - x[fl][0], x[w][1] - x[fl][1], x[w][2] - x[fl][2]};
    const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    const double hbar = 0.5 * (h[w] + h[fl]), rc = kappa * hbar;
    if (rsq >= rc * rc) continue;
    body(w, fl, d, rsq, hbar, rc);
  }
}

// the fluid particles' wall colour (column 0) and m (columns 1-3)
template <int DIM, class SHAPE>
void Walls::moment_pairs(const Model &model, const double *h)
{
  using KE = KernelEval<DIM, SHAPE>;
  const int *type = atom->type;
  const double *rmass = atom->rmass, *mass = atom->mass;
  wall_fluid_pairs(h, SHAPE::kappa, [&](int w, int fl, const double *d, double rsq, double hbar, double) {
    const double vw = (rmass ? rmass[w] : mass[type[w]]) / model.material[type[w]].rho0;
    const double vW = vw * KE::w(sqrt(rsq), 1.0 / hbar);
    sum[fl][0] += vW;
    for (int k = 0; k < 3; k++) sum[fl][1 + k] += vW * d[k];
  });
}

// g into columns 1-3 of the owned fluid particles (0 where f is not checked)
void Walls::directions(const Model &model)
{
  const int *mask = atom->mask, *type = atom->type;
  const double *rmass = atom->rmass, *mass = atom->mass;
  const double dinv = 1.0 / domain->dimension;
  for (int i = 0; i < atom->nlocal; i++) {
    double *s = sum[i];
    const double len = sqrt(s[1] * s[1] + s[2] * s[2] + s[3] * s[3]);
    // the particle's own spacing stands in for the wall's in the threshold
    const double spacing = pow((rmass ? rmass[i] : mass[type[i]]) / model.material[type[i]].rho0, dinv);
    const bool checked = !(mask[i] & bit) && s[0] > COLOUR_MIN && s[0] <= Model::WALL_INSIDE &&
        len > DIRECTION_MIN * spacing * s[0];
    for (int k = 1; k <= 3; k++) s[k] = checked ? s[k] / len : 0.0;
  }
}

void Walls::depths(const Model &model, const double *h)
{
  const int nall = atom->nlocal + atom->nghost;
  for (int i = 0; i < nall; i++) {
    sum[i][4] = -BIG;
    for (int k = 5; k < NSUM; k++) sum[i][k] = 0.0;
  }
  model.kernel.dispatch([&](auto dim, auto shape) {
    depth_pairs<decltype(dim)::value, decltype(shape)>(model, h);
  });
}

// per fluid particle the best margin D + 1.25 s - rc (column 4) and its D, s, rc (5-7)
template <int DIM, class SHAPE>
void Walls::depth_pairs(const Model &model, const double *h)
{
  const int *type = atom->type;
  const double *rmass = atom->rmass, *mass = atom->mass;
  wall_fluid_pairs(h, SHAPE::kappa, [&](int w, int fl, const double *d, double, double, double rc) {
    double *s = sum[fl];
    if (s[1] == 0.0 && s[2] == 0.0 && s[3] == 0.0) return;    // not checked
    const double depth = d[0] * s[1] + d[1] * s[2] + d[2] * s[3];
    const double spacing = pow((rmass ? rmass[w] : mass[type[w]]) / model.material[type[w]].rho0, 1.0 / DIM);
    const double margin = depth + (1.0 + LAYER_SLACK) * spacing - rc;
    if (margin > s[4]) {
      s[4] = margin;
      s[5] = depth;
      s[6] = spacing;
      s[7] = rc;
    }
  });
}

void Walls::thickness_verdict(const Model &model)
{
  const int *mask = atom->mask;
  double **x = atom->x;
  bigint local = 0, count = 0;
  // the worst particle: its margin (with its rank, MPI_MINLOC), then its values
  struct {
    double margin;
    int rank;
  } worst = {BIG, comm->me}, worst_all;
  double v[9] = {0.0};    // tag, x (3), D, s, rc, c_w, h_max
  for (int i = 0; i < atom->nlocal; i++) {
    const double *s = sum[i];
    if ((mask[i] & bit) || (s[1] == 0.0 && s[2] == 0.0 && s[3] == 0.0)) continue;
    if (s[4] >= 0.0) continue;
    local++;
    if (s[4] < worst.margin) {
      worst.margin = s[4];
      const double vi[9] = {(double) atom->tag[i], x[i][0], x[i][1], x[i][2], s[5], s[6], s[7], s[0], 0.0};
      for (int k = 0; k < 9; k++) v[k] = vi[k];
    }
  }
  MPI_Allreduce(&local, &count, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (count == 0) return;
  MPI_Allreduce(&worst, &worst_all, 1, MPI_DOUBLE_INT, MPI_MINLOC, world);
  MPI_Bcast(v, 9, MPI_DOUBLE, worst_all.rank, world);
  const double depth = v[4], spacing = v[5], rc = v[6];
  const double support = model.kernel.support() * model.h_max;
  error->all(FLERR,
             "pair sphgrid: wall group '{}' is thinner than the support: {} fluid particles have their "
             "kernel cut off behind the wall, e.g. atom {} at ({:.6g}, {:.6g}, {:.6g}), wall colour "
             "{:.3g}: along the wall normal its support reaches kappa hbar = {:.6g} from it, but the "
             "wall's deepest particle only {:.6g}, so the wall ends about {:.6g} ({:.3g} wall "
             "particle spacings of {:.6g}) short of the support's edge. Remedy: make the "
             "wall at least kappa h_max = {:.6g} thick, {} layers of spacing {:.6g} (the examples use "
             "ceil(kappa h / dx) + 1 layers), or use a smaller h",
             settings.group, count, (bigint) v[0], v[1], v[2], v[3], v[7], rc, depth,
             rc - depth - 0.5 * spacing, (rc - depth - 0.5 * spacing) / spacing, spacing, support,
             (int) ceil(support / spacing - 1.0e-9), spacing);
}

int Walls::pack_direction(int n, const int *list, double *buf) const
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 1; c <= NDIRECTION; c++) buf[m++] = sum[list[k]][c];
  return m;
}

void Walls::unpack_direction(int first, int n, const double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 1; c <= NDIRECTION; c++) sum[i][c] = buf[m++];
}

int Walls::pack_depth(int first, int n, double *buf) const
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 4; c < 4 + NDEPTH; c++) buf[m++] = sum[i][c];
  return m;
}

// the owner keeps the best margin of its ghosts' pairs
void Walls::unpack_depth(int n, const int *list, const double *buf)
{
  for (int k = 0, m = 0; k < n; k++, m += NDEPTH) {
    double *s = sum[list[k]];
    if (buf[m] > s[4])
      for (int c = 0; c < NDEPTH; c++) s[4 + c] = buf[m + c];
  }
}

void Walls::state(const Model &model, double *rho, double *p)
{
  const int nlocal = atom->nlocal;
  const int *type = atom->type;
  double **v = atom->v;
  const double *const accel = settings.accel;
  // (wall_index holds the owned wall particles first, in index order)
  for (const int i : wall_index) {
    if (i >= nlocal) break;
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

void Walls::columns(Columns &columns, const Model &model, const double *rho, const double *p, bool artificial,
                    bool one_mass)
{
  const int n = (int) wall_index.size();
  columns.density_columns_of(wall_index.data(), n, model, rho, p, artificial, one_mass);
  if (settings.mode == NOSLIP)
    for (int q = 0; q < n; q++) {
      const int i = wall_index[q];
      for (int k = 0; k < 3; k++) columns.col[Columns::CVVX + k][i] = vwall[i][k];
    }
}

int Walls::pack_sums(int first, int n, double *buf, bool step) const
{
  const int *mask = atom->mask;
  int m = 0;
  for (int i = first; i < first + n; i++) {
    if (step && !(mask[i] & bit)) buf[m++] = colour[i];
    else
      for (int k = 0; k < NSUM; k++) buf[m++] = sum[i][k];
  }
  return m;
}

void Walls::unpack_sums(int n, const int *list, const double *buf, bool step)
{
  const int *mask = atom->mask;
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int i = list[k];
    if (step && !(mask[i] & bit)) colour[i] += buf[m++];
    else
      for (int c = 0; c < NSUM; c++) sum[i][c] += buf[m++];
  }
}

int Walls::pack_state(int n, const int *list, const double *rho, const double *p, double *buf) const
{
  const int *mask = atom->mask;
  int m = 0;
  for (int k = 0; k < n; k++) {
    const int j = list[k];
    if (!(mask[j] & bit)) continue;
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
  const int *mask = atom->mask;
  int m = 0;
  for (int i = first; i < first + n; i++) {
    if (!(mask[i] & bit)) continue;
    rho[i] = buf[m++];
    p[i] = buf[m++];
    vwall[i][0] = buf[m++];
    vwall[i][1] = buf[m++];
    vwall[i][2] = buf[m++];
  }
}

double Walls::memory_usage() const
{
  return (sum ? (double) (NSUM + 4) * nmax * sizeof(double) : 0.0) +
      (double) (pair_wall.capacity() + pair_fluid.capacity() + wall_index.capacity()) * sizeof(int);
}
