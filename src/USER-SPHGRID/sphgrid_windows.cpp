/* ----------------------------------------------------------------------
   USER-SPHGRID: neighbour windows and their pruning (see sphgrid_windows.h)
------------------------------------------------------------------------- */

#include "sphgrid_windows.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <vector>

using namespace LAMMPS_NS;
using namespace SPHGrid;

void Windows::reserve(Memory *memory, int nstart, int nwin, int nrest)
{
  if (nstart > start_max) {
    start_max = nstart;
    memory->destroy(start);
    memory->destroy(rest_start);
    memory->create(start, start_max, "pair:win_start");
    memory->create(rest_start, start_max, "pair:rest_start");
  }
  if (nwin > win_max) {
    win_max = MAX(2 * win_max, nwin + 1024);
    memory->grow(first, win_max, "pair:win_first");
    memory->grow(bits, win_max, "pair:win_bits");
  }
  if (nrest > rest_max) {
    rest_max = MAX(2 * rest_max, nrest + 1024);
    memory->grow(rest, rest_max, "pair:rest_j");
  }
}

void Windows::destroy(Memory *memory)
{
  memory->destroy(start);
  memory->destroy(first);
  memory->destroy(bits);
  memory->destroy(rest_start);
  memory->destroy(rest);
  start_max = win_max = rest_max = 0;
}

/* ---------------------------------------------------------------------- */

NeighborWindows::NeighborWindows(LAMMPS *lmp) :
    Pointers(lmp), win(&listwin), win_ncalls(-1), win_pairs(0), prune_mode(PRUNE_AUTO), prune_user(0.0),
    prune_margin(0.0), prune_rate(-1.0), prune_step(-1), xprune(nullptr), xprune_len(0), last_drift(0.0),
    last_drift_step(-1), drift_tracked(false), list_step(-1), list_life(-1), nprune(0), nrebuild(0),
    nsteps_run(0)
{
}

NeighborWindows::~NeighborWindows()
{
  listwin.destroy(memory);
  prunedwin.destroy(memory);
  memory->destroy(xprune);
}

void NeighborWindows::set_prune(int mode, double margin)
{
  prune_mode = mode;
  prune_user = margin;
  prune_rate = -1.0;
}

void NeighborWindows::begin_run()
{
  win_ncalls = -1;    // a new run's lists: Neighbor::init() restarts ncalls
  prune_step = list_step = list_life = -1;
  drift_tracked = false;
  nprune = nrebuild = nsteps_run = 0;
  if (prune_mode == PRUNE_MARGIN && prune_user > neighbor->skin)
    error->all(FLERR,
               "pair_style sphgrid prune {:.8g} is larger than the neighbor skin {:.8g}, where the "
               "list itself holds every pair the margin would keep: use a margin below the skin, "
               "or prune auto",
               prune_user, neighbor->skin);
}

bool NeighborWindows::list_changed() const
{
  return win_ncalls != neighbor->ncalls;
}

bool NeighborWindows::tracking(bool fresh, int nall) const
{
  return prune_mode != PRUNE_NO && !fresh && drift_tracked && nall <= xprune_len;
}

/* ----------------------------------------------------------------------
   the windows of the half list (see the header): per list entry, its j
   sorted (an insertion sort: LAMMPS lists them in runs ascending per bin),
   then covered from the smallest up, each window starting at the first j
   not yet covered. Built once per neighbour list build.
------------------------------------------------------------------------- */

void NeighborWindows::build(NeighList *list)
{
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  Windows &L = listwin;
  L.reserve(memory, inum + 1, 0, 0);
  std::vector<int> js;
  int nw = 0, nr = 0;
  bigint pairs = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int jnum = numneigh[i];
    const int *jlist = firstneigh[i];
    js.resize(jnum);
    for (int q = 0; q < jnum; q++) {
      const int j = jlist[q] & NEIGHMASK;
      int p = q;
      for (; p > 0 && js[p - 1] > j; p--) js[p] = js[p - 1];
      js[p] = j;
    }
    pairs += jnum;
    L.start[ii] = nw;
    L.rest_start[ii] = nr;
    // at most jnum windows and jnum gathered j more
    L.reserve(memory, 0, nw + jnum, nr + jnum);
    for (int q = 0; q < jnum;) {
      const int j0 = js[q], q0 = q;
      int b = 0;
      for (; q < jnum && js[q] < j0 + LANES; q++) b |= LANE_BIT[js[q] - j0];
      if (q - q0 >= WINDOW_MIN) {
        L.first[nw] = j0;
        L.bits[nw] = (unsigned char) b;
        nw++;
      } else
        for (int p = q0; p < q; p++) L.rest[nr++] = js[p];
    }
  }
  L.start[inum] = nw;
  L.rest_start[inum] = nr;
  win_pairs = pairs;
  win_ncalls = neighbor->ncalls;
  nrebuild++;
  list_life = list_step >= 0 ? update->ntimestep - list_step : -1;
  list_step = update->ntimestep;
}

/* ----------------------------------------------------------------------
   Pruning (see the header). The drift since the last prune,
     2 max_i |x_i - x_i^0| + kappa max_i |h_i - h_i^0|,
   over owned and ghost particles, bounds how much closer two particles can
   have come and how much their support can have grown: a pair left out at
   |x_i^0 - x_j^0| >= kappa hbar^0 + margin stays outside its support while
   the drift is below the margin. The continuity rate evaluates its pairs at
   the midpoints x - dt/2 v, so their displacement counts too. Ghosts keep
   their indices between list builds, and a list build (which any exchange,
   sort or new ghost set comes with) prunes afresh.
------------------------------------------------------------------------- */

void NeighborWindows::prune_if_needed(bool fresh, bool tracked, NeighList *list, const Columns &columns,
                                      const Model &model)
{
  if (prune_mode == PRUNE_NO) {
    win = &listwin;
    return;
  }
  const int nall = atom->nlocal + atom->nghost;
  const bigint step = update->ntimestep;
  if (!fresh) {
    if (!tracked) return;    // walking LAMMPS's list to its next build
    last_drift_step = step;    // last_drift: set_drift()
    if (last_drift < prune_margin) return;
  }
  // a list that LAMMPS rebuilds (about) every step, as with neigh_modify
  // every 1 check no, is walked as it is: a prune costs about 2/3 of a force
  // pass, and its list would serve fewer steps than repay that
  if (fresh && !update->setupflag && list_life >= 0 && list_life < PRUNE_MIN_LIFE) {
    win = &listwin;
    drift_tracked = false;
    return;
  }
  // the drift per step since the last prune (the latest drift seen: a list
  // build renumbers the particles)
  if (prune_step >= 0 && last_drift_step > prune_step)
    prune_rate = last_drift / (double) (last_drift_step - prune_step);

  // the margin must hold the continuity rate's midpoints from the start:
  // at least twice their own drift 2 max |x - dt/2 v - x|
  using C = Columns;
  const double *const X = columns.col[C::CX], *const Y = columns.col[C::CY], *const Z = columns.col[C::CZ];
  const double *const XM = columns.col[C::CXM], *const YM = columns.col[C::CYM], *const ZM = columns.col[C::CZM];
  double m2 = 0.0;
#pragma omp simd reduction(max : m2)
  for (int i = 0; i < nall; i++) {
    const double dx = XM[i] - X[i], dy = YM[i] - Y[i], dz = ZM[i] - Z[i];
    const double a = dx * dx + dy * dy + dz * dz;
    m2 = m2 > a ? m2 : a;
  }
  const double skin = neighbor->skin;
  double margin;
  if (prune_mode == PRUNE_MARGIN) margin = prune_user;
  else if (prune_rate < 0.0) margin = 0.25 * skin;    // no drift seen yet
  else margin = MIN(MAX(PRUNE_INTERVAL * prune_rate, skin / 16.0), skin);
  margin = MAX(margin, 4.0 * sqrt(m2));
  prune_step = step;
  last_drift = 0.0;
  last_drift_step = step;
  drift_tracked = true;
  if (margin >= skin) {    // the list itself: pruning would drop next to nothing
    prune_margin = skin;
    win = &listwin;
  } else {
    prune(margin, list, columns, model);
    win = &prunedwin;
  }
  // the positions the drift is measured from (also with the list itself, for the drift rate)
  // (x, y, z in 3d, h with more than one h: the columns the drift reads)
  const int dim = domain->dimension;
  if (nall > xprune_len) {
    xprune_len = atom->nmax > nall ? atom->nmax : nall;
    memory->destroy(xprune);
    memory->create(xprune, (dim + 1) * xprune_len, "pair:xprune");
  }
  const double *const H = columns.col[C::CH];
  const double *const from[4] = {X, Y, dim == 3 ? Z : H, H};
  for (int k = 0; k < dim + !model.uniform_h(); k++)
    for (int i = 0; i < nall; i++) xprune[k * xprune_len + i] = from[k][i];
  nprune++;
}

// the windows of the pairs within kappa hbar + margin at the current positions
void NeighborWindows::prune(double margin, NeighList *list, const Columns &columns, const Model &model)
{
  if (!model.uniform_h()) prune<true>(margin, list, columns, model);
  else prune<false>(margin, list, columns, model);
  prune_margin = margin;
}

// Branch-free, as the pair loops: the lanes' distances vectorise, a window's
// kept lanes become a bit mask, and windows and rest are written whether
// kept or not and counted only if kept (the stores past the end land in
// the LANES of slack that reserve() adds).
template <bool VARH>
void NeighborWindows::prune(double margin, NeighList *list, const Columns &columns, const Model &model)
{
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const Windows &L = listwin;
  Windows &P = prunedwin;
  // a window that keeps fewer than WINDOW_MIN pairs moves them to the rest
  P.reserve(memory, inum + 1, L.start[inum] + LANES,
            L.rest_start[inum] + (WINDOW_MIN - 1) * L.start[inum] + LANES);
  using C = Columns;
  const double *const X = columns.col[C::CX], *const Y = columns.col[C::CY], *const Z = columns.col[C::CZ];
  const double *const H = columns.col[C::CH];
  const double half_kappa = 0.5 * model.kernel.support();
  const double r_u = 2.0 * half_kappa * model.h_max + margin, lim_u = r_u * r_u;
  const int *const Lfirst = L.first, *const Lrest = L.rest, *const Lstart = L.start, *const Lrs = L.rest_start;
  const unsigned char *const Lbits = L.bits;
  int *const Pfirst = P.first, *const Prest = P.rest;
  unsigned char *const Pbits = P.bits;
  int nw = 0, nr = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi = X[i], yi = Y[i], zi = Z[i], hi = H[i];
    // rsq - (kappa hbar + margin)^2: below 0 for a pair to keep
    const auto excess = [=](int j) SPHGRID_INLINE {
      const double dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
      const double r = half_kappa * (hi + H[j]) + margin;
      return dx * dx + dy * dy + dz * dz - (VARH ? r * r : lim_u);
    };
    P.start[ii] = nw;
    P.rest_start[ii] = nr;
    for (int e = Lstart[ii]; e < Lstart[ii + 1]; e++) {
      const int j0 = Lfirst[e];
      // (64-bit lane bits, as wide as the distances: the reduction vectorises)
      long long kept = 0;
#pragma omp simd reduction(| : kept)
      for (int k = 0; k < LANES; k++) kept |= excess(j0 + k) < 0.0 ? LANE_BIT64[k] : 0;
      const int keep = (int) kept & Lbits[e];
      const int n = popcount8(keep);
      const bool window = n >= PRUNED_WINDOW_MIN;
      Pfirst[nw] = j0;
      Pbits[nw] = (unsigned char) keep;
      nw += window;
      const int to_rest = window ? 0 : keep;
      for (int k = 0; k < LANES; k++) {
        Prest[nr] = j0 + k;
        nr += (to_rest >> k) & 1;
      }
    }
    for (int q = Lrs[ii]; q < Lrs[ii + 1]; q++) {
      const int j = Lrest[q];
      Prest[nr] = j;
      nr += excess(j) < 0.0;
    }
  }
  P.start[inum] = nw;
  P.rest_start[inum] = nr;
}

/* ----------------------------------------------------------------------
   at set-up, over all ranks: how the lists fell into windows. Few pairs in
   windows means that the neighbours of a particle lie far apart in memory.
------------------------------------------------------------------------- */

void NeighborWindows::statistics(NeighList *list)
{
  const int inum = list->inum;
  // per window set (the list's, the pruned one): pairs, windows, pairs in
  // the rest, gathered blocks, lanes computed
  double local[12] = {(double) inum, (double) win_pairs};
  const Windows *sets[2] = {&listwin, win};
  for (int w = 0; w < 2; w++) {
    const Windows &S = *sets[w];
    double *v = local + 2 + 5 * w;
    for (int e = 0; e < S.start[inum]; e++)
      for (int k = 0; k < LANES; k++) v[0] += (S.bits[e] & LANE_BIT[k]) != 0;
    v[0] += S.rest_start[inum];
    v[1] = S.start[inum];
    v[2] = S.rest_start[inum];
    v[4] = LANES * v[1];
    for (int ii = 0; ii < inum; ii++) {
      const int nrest = S.rest_start[ii + 1] - S.rest_start[ii];
      const int blocks = nrest > SCALAR_REST_MAX ? (nrest + LANES - 1) / LANES : 0;
      v[3] += blocks;
      v[4] += blocks ? LANES * blocks : nrest;
    }
  }
  double all[12];
  MPI_Allreduce(local, all, 12, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me != 0 || all[0] == 0.0 || all[1] == 0.0) return;
  const double n = all[0];
  const double *L = all + 2, *P = all + 7;
  const double in_windows = 1.0 - L[2] / L[0];
  std::string mesg = fmt::format(
      "pair sphgrid: {:.1f} list candidates per particle, {:.0f} % of them in {:.2f} windows of "
      "{} consecutive particles, the rest in {:.2f} gathered blocks{}\n",
      L[0] / n, 100.0 * in_windows, L[1] / n, LANES, L[3] / n,
      in_windows < 0.25 ? "; sorting the atoms more often (atom_modify sort) would put more in windows"
                        : "");
  if (win == &prunedwin)
    mesg += fmt::format("pair sphgrid: pruned to the support + {:.4g}: {:.1f} candidates per particle in "
                        "{:.2f} windows and {:.2f} gathered blocks, {:.0f} lanes per particle ({:.0f} "
                        "without pruning)\n",
                        prune_margin, P[0] / n, P[1] / n, P[3] / n, P[4] / n, L[4] / n);
  utils::logmesg(lmp, mesg);
}

/* ----------------------------------------------------------------------
   end of a run: how often the windows were pruned
------------------------------------------------------------------------- */

void NeighborWindows::finish()
{
  if (prune_mode == PRUNE_NO || nsteps_run == 0) return;
  double local[2] = {(double) nprune, (double) nrebuild}, all[2], margin;
  MPI_Allreduce(local, all, 2, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&prune_margin, &margin, 1, MPI_DOUBLE, MPI_MIN, world);
  if (comm->me == 0)
    utils::logmesg(lmp,
                   "pair sphgrid: {:.1f} prunes and {:.1f} list builds per rank in {} steps; last "
                   "margin {:.4g} ({}, neighbor skin {:.4g})\n",
                   all[0] / comm->nprocs, all[1] / comm->nprocs, nsteps_run, margin,
                   prune_mode == PRUNE_AUTO ? "prune auto" : "prune margin", neighbor->skin);
}

double NeighborWindows::memory_usage() const
{
  double bytes = 0.0;
  for (const Windows *w : {&listwin, &prunedwin})
    bytes += 2.0 * w->start_max * sizeof(int) + (double) w->win_max * (sizeof(int) + 1) +
        (double) w->rest_max * sizeof(int);
  bytes += (domain->dimension + 1.0) * xprune_len * sizeof(double);
  return bytes;
}
