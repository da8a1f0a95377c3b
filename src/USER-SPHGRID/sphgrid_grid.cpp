/* ----------------------------------------------------------------------
   USER-SPHGRID: the paper's grid on LAMMPS's bins (see sphgrid_grid.h)
------------------------------------------------------------------------- */

#include "sphgrid_grid.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "math_const.h"
#include "neighbor.h"

#include <cmath>
#include <vector>

using namespace LAMMPS_NS;
using namespace SPHGrid;
using MathConst::MY_PI;

static constexpr double BIG = 1.0e300;

Grid::~Grid()
{
  // give the neighbor bins back to LAMMPS's default if this grid set them
  if (binsize_set > 0.0 && neighbor->binsizeflag && neighbor->binsize_user == binsize_set)
    neighbor->binsizeflag = 0;
}

/* ----------------------------------------------------------------------
   h over all ranks: h_max sizes the ghost cut-off and the paper's cell, the
   largest h of each type sizes that type's pair cut-offs
------------------------------------------------------------------------- */

void Grid::h_statistics(Model &model, const double *h)
{
  const int ntypes = atom->ntypes;
  const int *type = atom->type;
  // per type: max h, -min h (MPI_MAX); sum of h and count (MPI_SUM)
  std::vector<double> ext(2 * (ntypes + 1), -BIG), sum(2 * (ntypes + 1), 0.0);
  for (int i = 0; i < atom->nlocal; i++) {
    const int t = type[i];
    ext[2 * t] = MAX(ext[2 * t], h[i]);
    ext[2 * t + 1] = MAX(ext[2 * t + 1], -h[i]);
    sum[2 * t] += h[i];
    sum[2 * t + 1] += 1.0;
  }
  std::vector<double> ext_all(ext.size()), sum_all(sum.size());
  MPI_Allreduce(ext.data(), ext_all.data(), (int) ext.size(), MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(sum.data(), sum_all.data(), (int) sum.size(), MPI_DOUBLE, MPI_SUM, world);

  double h_max = 0.0, h_min = BIG, hsum = 0.0, count = 0.0;
  for (int t = 1; t <= ntypes; t++) {
    if (sum_all[2 * t + 1] == 0.0) continue;
    h_max = MAX(h_max, ext_all[2 * t]);
    h_min = MIN(h_min, -ext_all[2 * t + 1]);
    hsum += sum_all[2 * t];
    count += sum_all[2 * t + 1];
  }
  if (!(h_max > 0.0))
    error->all(FLERR, "pair sphgrid: no particle has a smoothing length > 0: create the particles "
                      "before the run and give them h (fix sphgrid h keyword or set ... d_h)");
  model.h_max = h_max;
  model.h_min = h_min;
  model.h_mean = hsum / count;
  // a type without particles gets h_max, so that particles given that type
  // later cannot miss pairs
  model.h_max_type.assign(ntypes + 1, 0.0);
  model.h_mean_type.assign(ntypes + 1, 0.0);
  for (int t = 1; t <= ntypes; t++) {
    model.h_max_type[t] = sum_all[2 * t + 1] > 0.0 ? ext_all[2 * t] : h_max;
    model.h_mean_type[t] = sum_all[2 * t + 1] > 0.0 ? sum_all[2 * t] / sum_all[2 * t + 1] : h_max;
  }
}

/* ----------------------------------------------------------------------
   The support against the box. A support larger than half a periodic box
   length is not an error in itself: LAMMPS's ghosts are the periodic images
   as atoms of their own, so i sums over every image of j (and its own)
   inside kappa hbar, which is the periodic system's kernel sum
   (unittest/lammps/test_extremes.py, test_box_one_cell_wide_sees_its_images,
   checks it against the same system repeated 4 times). What breaks as h
   grows against the particle spacing is LAMMPS's list: a particle's list
   (half list: about half its neighbours within kappa h_max + skin) may hold
   at most neigh_modify one entries, else the run stops with "Neighbor list
   overflow, boost neigh_modify one", which names neither h nor the box.
   At uniform mean density n = N / V (V the box volume in the kernel's
   dimensions: in 2d z does not count) a particle has about
     n V_d(kappa h_max + skin) / 2
   list entries, V_d the ball's volume (pi R^2, 4/3 pi R^3); where a
   non-periodic box length L is below the ball's diameter 2R the ball is
   scaled by L / 2R, which bounds from below the slab of the ball a particle
   in the middle of it sees. So the estimate is at or below the fullest
   list of a uniform system (a fluid that fills part of a box has a lower
   mean density): it stops a run only where LAMMPS's list would overflow,
   and says why (the h, the support against each periodic length, the box)
   and what to do. LAMMPS's fullest half list holds more than the mean (up to
   ~15 % in a box of a few supports), so between ~0.85 and 1 times
   neigh_modify one LAMMPS's own message can still come first; the remedy's
   neigh_modify one is 1.5 times the estimate for that reason.
------------------------------------------------------------------------- */

void Grid::check_box(const Model &model)
{
  const double kappa = model.kernel.support(), rc = kappa * model.h_max, R = rc + neighbor->skin;
  const int dim = domain->dimension;
  double volume = 1.0, ball = dim == 2 ? MY_PI * R * R : 4.0 / 3.0 * MY_PI * R * R * R;
  double shortest = BIG;
  int dshort = -1;
  for (int d = 0; d < dim; d++) {
    const double L = domain->prd[d];
    volume *= L;
    if (!domain->periodicity[d]) {
      if (L < 2.0 * R) ball *= L / (2.0 * R);
    } else if (L < shortest) {
      shortest = L;
      dshort = d;
    }
  }
  const double density = (double) atom->natoms / volume;
  const double entries = 0.5 * density * ball;
  if (entries <= neighbor->oneatom) return;
  // the h whose list fills neigh_modify one at this density (periodic box)
  const double Rfit = dim == 2 ? sqrt(2.0 * neighbor->oneatom / (density * MY_PI))
                               : cbrt(2.0 * neighbor->oneatom / (density * 4.0 / 3.0 * MY_PI));
  const double hfit = MAX(Rfit - neighbor->skin, 0.0) / kappa;
  const std::string box = dim == 2 ? fmt::format("{:.6g} x {:.6g}", domain->prd[0], domain->prd[1])
                                   : fmt::format("{:.6g} x {:.6g} x {:.6g}", domain->prd[0],
                                                 domain->prd[1], domain->prd[2]);
  const std::string wrap = dshort < 0 ? std::string()
      : fmt::format(" The support is {:.3g} times the periodic box length {:.6g} in {}{}.", rc / shortest,
                    shortest, dshort == 0 ? "x" : dshort == 1 ? "y" : "z",
                    rc > 0.5 * shortest ? ": the kernel reaches around the box, a particle meets several images of "
                                          "each neighbour" : "");
  error->all(FLERR,
             "pair sphgrid: the support kappa h_max = {:.6g} x {:.6g} = {:.6g} is too large for the "
             "neighbour lists: at the mean density of {} particles in the box {} a particle has about "
             "{:.0f} neighbours within kappa h_max + skin, {:.0f} of them in its half list: more than "
             "neigh_modify one {}, so LAMMPS would stop with \"Neighbor list overflow\".{} Remedy: "
             "a smaller h (about h_max <= {:.4g} fits; SPH uses h of 1 to 2 particle spacings, "
             "fix sphgrid h or set ... d_h), or more particles at a finer spacing, or neigh_modify one "
             "{:.0f} page {:.0f} (a larger list at that cost)",
             kappa, model.h_max, rc, atom->natoms, box, 2.0 * entries, entries, neighbor->oneatom, wrap, hfit,
             ceil(1.5 * entries), MAX(10.0 * ceil(1.5 * entries), (double) neighbor->pgsize));
}

/* ----------------------------------------------------------------------
   The paper's grid: cells of side kappa h_max (1 + eps) and a stencil of the
   own and adjacent cells. LAMMPS's stencil must cover the list cut-off
   kappa h_max + skin, so the neighbor skin plays the part of the paper's
   margin: the cell is kappa h_max (1 + max(eps, skin / (kappa h_max))) and
   the stencil stays 3^d.
------------------------------------------------------------------------- */

std::string Grid::set_bins(const Model &model, int bins, double eps)
{
  const double cutoff = model.kernel.support() * model.h_max;
  const double eps_eff = MAX(eps, neighbor->skin / cutoff);
  const bool user_bins = neighbor->binsizeflag && neighbor->binsize_user != binsize_set;
  if (neighbor->style == Neighbor::NSQ) return "brute-force search (neighbor nsq), no bins";
  if (neighbor->style == Neighbor::MULTI) {
    // LAMMPS bins each collection by its own cut-off (the per-type h)
    if (binsize_set > 0.0 && neighbor->binsizeflag && neighbor->binsize_user == binsize_set)
      neighbor->binsizeflag = 0;
    binsize_set = 0.0;
    return "neighbor multi: bins and stencils per collection, from the per-type cut-offs";
  }
  if (bins == PAPER && !user_bins) {
    const double bin = cutoff * (1.0 + eps_eff);
    neighbor->binsizeflag = 1;
    neighbor->binsize_user = binsize_set = bin;
    return fmt::format("the paper's grid: bins of side kappa h_max (1 + eps) = {:.8g} with eps = {:.4g}{}, "
                       "own and adjacent bins searched", bin, eps_eff,
                       eps_eff > eps ? " (the neighbor skin over kappa h_max)" : "");
  }
  if (user_bins)
    return fmt::format("neighbor bins of side {:.8g} set by neigh_modify binsize", neighbor->binsize_user);
  if (binsize_set > 0.0) neighbor->binsizeflag = 0;
  binsize_set = 0.0;
  return "LAMMPS's default bins (half the list cut-off)";
}

/* ----------------------------------------------------------------------
   A neighbour search binned for h_max makes every particle scan the cells of
   the largest h: about ((kappa h_max + skin) / (kappa h + skin))^d times the
   candidates its own h needs. Warn when that factor exceeds 4 and name the
   remedy: LAMMPS's neighbor multi bins each type by its own cut-off.
------------------------------------------------------------------------- */

void Grid::warn_search_cost(const Model &model)
{
  if (comm->me != 0 || neighbor->style == Neighbor::NSQ) return;
  const double kappa = model.kernel.support(), skin = neighbor->skin;
  const int d = domain->dimension;
  auto factor = [&](double hbig, double htyp) {
    return pow((kappa * hbig + skin) / (kappa * htyp + skin), d);
  };
  constexpr double WORTH_WARNING = 4.0;
  const std::vector<double> &htype = model.h_max_type, &htype_mean = model.h_mean_type;
  int worst = 0;
  double worst_factor = 0.0;
  for (int t = 1; t <= atom->ntypes; t++) {
    const double ft = factor(htype[t], htype_mean[t]);
    if (ft > worst_factor) {
      worst_factor = ft;
      worst = t;
    }
  }
  if (neighbor->style == Neighbor::MULTI) {
    if (worst_factor > WORTH_WARNING)
      error->warning(FLERR, "pair sphgrid: the smoothing lengths of type {} range up to {:.4g}, "
                     "{:.3g} times their mean {:.4g}: neighbor multi bins a type by its largest h, "
                     "so its particles scan about {:.3g} times the candidates they need. Give the "
                     "large-h particles an atom type of their own",
                     worst, htype[worst], htype[worst] / htype_mean[worst], htype_mean[worst],
                     worst_factor);
    return;
  }
  const double h_max = model.h_max, h_mean = model.h_mean;
  const double f = factor(h_max, h_mean);
  if (f <= WORTH_WARNING) return;
  error->warning(FLERR, "pair sphgrid: the largest smoothing length {:.4g} is {:.3g} times the mean "
                 "{:.4g}: with neighbor bins sized for it every particle scans about {:.3g} times "
                 "the candidates it needs (the grid degrades toward brute force). Remedy: {}use "
                 "'neighbor {:.4g} multi', which bins each type by its own cut-off "
                 "(doc/src/pair_sphgrid.rst)",
                 h_max, h_max / h_mean, h_mean, f,
                 worst_factor > WORTH_WARNING ? "give the large-h particles an atom type of their own and " : "",
                 skin);
}
