/* ----------------------------------------------------------------------
   USER-SPHGRID: pair sphgrid

   Weakly compressible SPH (Monaghan, Annu. Rev. Astron. Astrophys. 30
   (1992) 543; Monaghan, Rep. Prog. Phys. 68 (2005) 1703) with:
   - a smoothing length h_i per particle and the symmetric pair kernel
     W(r_ij, hbar), hbar = (h_i + h_j) / 2: i and j interact when
     r_ij < kappa hbar, i.e. r_ij < h_i + h_j for a support of 2h
     (Afanasiev, Makarchuk & Popov, the paper this package implements);
   - the momentum-conserving pressure term
       dv_i/dt = - sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij
     (Monaghan 1992, eq. 3.3);
   - Morris laminar viscosity (Morris, Fox & Zhu, J. Comput. Phys. 136
     (1997) 214, eq. 8)
       dv_i/dt += sum_j m_j (mu_i + mu_j) r_ij.grad_i W_ij v_ij
                        / (rho_i rho_j (r_ij^2 + eta^2 hbar^2));
     Morris's eta = 0.1 biases the viscous term low by 0.6 % to 1.5 % on a
     lattice, depending on kernel and h/dx (doc/src/pair_sphgrid.rst); the
     default eta = 0.01 keeps r = 0 finite at a ~0.01 % bias;
   - Monaghan artificial viscosity (Monaghan 1992, eq. 4.1-4.2);
   - density by the continuity equation
       drho_i/dt = sum_j m_j v_ij . grad_i W_ij   (Monaghan 1992, eq. 2.12),
     in a pass of its own before the forces, so that fix sphgrid advances
     rho with x and the forces see rho^{n+1} (the leapfrog of v and rho), or
     by summation rho_i = sum_j m_j W_ij (Monaghan 1992, eq. 2.7);
   - the generalized wall boundary of Adami, Hu & Adams, J. Comput. Phys.
     231 (2012) 7057, eq. 22-23 and 27-28.
   Each optional term is a template bit of the pair loop: a term a deck does
   not switch on is not compiled into the loop it runs.
------------------------------------------------------------------------- */

#include "pair_sphgrid.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_sphgrid.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <type_traits>
#include <vector>

using namespace LAMMPS_NS;
using namespace SPHGrid;

static constexpr double BIG = 1.0e300;

// lanes of the pair loops: the doubles of one vector register
#ifndef SPHGRID_LANES    // -DSPHGRID_LANES=N overrides (for measurements)
#if defined(__AVX512F__)
#define SPHGRID_LANES 8
#elif defined(__AVX__)
#define SPHGRID_LANES 4
#else
#define SPHGRID_LANES 2
#endif
#endif
static constexpr int LANES = SPHGRID_LANES;

// a pair function that must inline into its vector loop: a call left in the
// loop body keeps it scalar
#if defined(__GNUC__)
#define SPHGRID_INLINE __attribute__((always_inline))
#else
#define SPHGRID_INLINE
#endif

/* ----------------------------------------------------------------------
   The j of one i's neighbour list (build_windows()): body(k, j, valid) for
   lane k, first over the windows, j = first + k, then over the j of the
   sparse windows in blocks of LANES, j = rest[...]. valid is false for a
   lane without a pair of the list (which gets j = i in a block past the
   rest's end), and such a lane must add nothing. The LANES j of a window are
   consecutive, so a column loads as one vector and a sum column updates as
   one; a block gathers. Per-lane sums acc[k] stay in registers to the
   list's end; no scalar remainder loop runs.
------------------------------------------------------------------------- */

#ifndef SPHGRID_WINDOW_MIN    // -DSPHGRID_WINDOW_MIN=N overrides (for measurements)
#define SPHGRID_WINDOW_MIN 3
#endif
// a window holds at least this many pairs; the j of sparser ones are gathered
static constexpr int WINDOW_MIN = SPHGRID_WINDOW_MIN;
#ifndef SPHGRID_SCALAR_REST_MAX    // -DSPHGRID_SCALAR_REST_MAX=N overrides (for measurements)
#define SPHGRID_SCALAR_REST_MAX 2
#endif
// a rest of at most this many j is run pair by pair, not gathered
static constexpr int SCALAR_REST_MAX = SPHGRID_SCALAR_REST_MAX;
#ifndef SPHGRID_PRUNE_INTERVAL    // -DSPHGRID_PRUNE_INTERVAL=N overrides (for measurements)
#define SPHGRID_PRUNE_INTERVAL 10
#endif
#ifndef SPHGRID_PRUNED_WINDOW_MIN    // -DSPHGRID_PRUNED_WINDOW_MIN=N overrides (for measurements)
#define SPHGRID_PRUNED_WINDOW_MIN 1
#endif
// a pruned window keeps its place with at least this many pairs; the pairs
// of sparser ones move to the rest (1: only empty windows are dropped)
static constexpr int PRUNED_WINDOW_MIN = SPHGRID_PRUNED_WINDOW_MIN;
// prune auto: the margin that the particles' drift fills in this many steps
static constexpr double PRUNE_INTERVAL = SPHGRID_PRUNE_INTERVAL;
// a list that lived fewer steps than this is not pruned at its next build
static constexpr int PRUNE_MIN_LIFE = 4;

namespace {
// a lane's bit in a window's mask (an array, not 1 << k: GCC does not
// vectorise the loop over a variable shift)
const int LANE_BIT[8] = {1, 2, 4, 8, 16, 32, 64, 128};
const long long LANE_BIT64[8] = {1, 2, 4, 8, 16, 32, 64, 128};
// the number of bits set in a window's mask
inline int popcount8(int b)
{
#if defined(__GNUC__)
  return __builtin_popcount(b);
#else
  int n = 0;
  for (int k = 0; k < 8; k++) n += (b >> k) & 1;
  return n;
#endif
}
// the sum of a pair loop's per-lane sums, pairwise: log2(LANES) vector adds
// where a sum lane by lane is LANES dependent scalar adds (GCC may not
// reorder a floating-point sum itself)
SPHGRID_INLINE inline double lane_sum(double *acc)
{
  for (int half = LANES / 2; half >= 1; half /= 2)
#pragma omp simd
    for (int k = 0; k < half; k++) acc[k] += acc[k + half];
  return acc[0];
}
}    // namespace
static_assert((SPHGRID_LANES & (SPHGRID_LANES - 1)) == 0, "the lanes are a power of two");
static_assert(SPHGRID_LANES <= 8, "a window's lanes are the 8 bits of an unsigned char");

template <class BODY> SPHGRID_INLINE inline void PairSPHGrid::for_neighbors(int ii, int i, BODY &&body) const
{
  // (locals, not members: a member read in the loop becomes a masked load of
  // a pointer, which keeps GCC from vectorising it)
  const Windows &w = *win;
  const int *const first = w.first, *const rest = w.rest;
  const unsigned char *const bits = w.bits;
  const int e1 = w.start[ii + 1];
  for (int e = w.start[ii]; e < e1; e++) {
    const int j0 = first[e];
    const int b = bits[e];
#pragma omp simd simdlen(SPHGRID_LANES)
    for (int k = 0; k < LANES; k++) {    // SPHGRID_VECTOR_LOOP: unittest/check_vectorised.py
      body(k, j0 + k, (b & LANE_BIT[k]) != 0);
    }
  }
  // a short rest costs less pair by pair than as a gathered block
  const int r0 = w.rest_start[ii], r1 = w.rest_start[ii + 1];
  if (r1 - r0 <= SCALAR_REST_MAX) {
    for (int q = r0; q < r1; q++) body(0, rest[q], true);
    return;
  }
  for (int q0 = r0; q0 < r1; q0 += LANES) {
#pragma omp simd simdlen(SPHGRID_LANES)
    for (int k = 0; k < LANES; k++) {    // SPHGRID_VECTOR_LOOP: unittest/check_vectorised.py
      const bool valid = q0 + k < r1;
      body(k, valid ? rest[q0 + k] : i, valid);
    }
  }
}

/* ---------------------------------------------------------------------- */

PairSPHGrid::PairSPHGrid(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 0;
  restartinfo = 0;
  one_coeff = 0;
  manybody_flag = 0;
  comm_forward = 5;
  comm_reverse = 8;

  density_mode = CONTINUITY_DENSITY;
  viscosity_mode = MORRIS_VISCOSITY;
  wall_mode = NO_WALL;
  bins_mode = BINS_PAPER;
  av_alpha = av_beta = 0.0;
  eps = 0.01;
  eta = 0.01;
  wall_accel[0] = wall_accel[1] = wall_accel[2] = 0.0;
  wallgroup = -1;
  wallbit = 0;
  wallgroup_name = nullptr;

  mat = nullptr;
  htype = htype_mean = nullptr;
  h_max = 0.0;
  binsize_set = 0.0;
  fix = nullptr;
  nmax = 0;
  for (auto &c : col) c = nullptr;
  colstore = nullptr;
  columns_set = 0;
  h_min = 0.0;
  one_mass = one_mu = 0.0;
  one_mass_term = false;
  listwin = prunedwin = Windows{nullptr, nullptr, nullptr, nullptr, nullptr, 0, 0, 0};
  win = &listwin;
  win_ncalls = -1;
  win_pairs = 0;
  prune_mode = PRUNE_AUTO;
  prune_user = prune_margin = 0.0;
  prune_rate = -1.0;
  prune_step = last_drift_step = -1;
  last_drift = 0.0;
  drift_tracked = false;
  list_step = list_life = -1;
  xprune = nullptr;
  xprune_len = 0;
  nprune = nrebuild = nsteps_run = 0;

  wallsum = vwall = nullptr;
  stage = COMM_RHO;
}

/* ---------------------------------------------------------------------- */

PairSPHGrid::~PairSPHGrid()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    delete[] mat;
    delete[] htype;
    delete[] htype_mean;
  }
  memory->destroy(colstore);
  listwin.destroy(memory);
  prunedwin.destroy(memory);
  memory->destroy(xprune);
  memory->destroy(wallsum);
  memory->destroy(vwall);
  delete[] wallgroup_name;
  // give the neighbor bins back to LAMMPS's default if this style set them
  if (binsize_set > 0.0 && neighbor->binsizeflag && neighbor->binsize_user == binsize_set)
    neighbor->binsizeflag = 0;
}

/* ---------------------------------------------------------------------- */

void PairSPHGrid::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  mat = new Material[n + 1];
  htype = new double[n + 1];
  htype_mean = new double[n + 1];
  for (int i = 0; i <= n; i++) htype[i] = htype_mean[i] = 0.0;
}

/* ----------------------------------------------------------------------
   pair_style sphgrid kernel keyword value ...
------------------------------------------------------------------------- */

void PairSPHGrid::settings(int narg, char **arg)
{
  if (narg < 1)
    error->all(FLERR, "Illegal pair_style sphgrid command: missing kernel; use one of {}",
               Kernel::names());

  Kernel::Type kt;
  if (!Kernel::parse(arg[0], kt))
    error->all(FLERR, "Unknown kernel '{}' in pair_style sphgrid: use one of {}", arg[0],
               Kernel::names());
  kern = Kernel(kt, domain->dimension);

  // defaults, so that a second pair_style command starts afresh
  density_mode = CONTINUITY_DENSITY;
  viscosity_mode = MORRIS_VISCOSITY;
  wall_mode = NO_WALL;
  bins_mode = BINS_PAPER;
  av_alpha = av_beta = 0.0;
  eps = 0.01;
  eta = 0.01;
  prune_mode = PRUNE_AUTO;
  prune_user = 0.0;
  prune_rate = -1.0;
  wall_accel[0] = wall_accel[1] = wall_accel[2] = 0.0;
  delete[] wallgroup_name;
  wallgroup_name = nullptr;

  int iarg = 1;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "density") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid density", error);
      const std::string v = arg[iarg + 1];
      if (v == "continuity") density_mode = CONTINUITY_DENSITY;
      else if (v == "summation") density_mode = SUMMATION_DENSITY;
      else
        error->all(FLERR, "Unknown density '{}' in pair_style sphgrid: use continuity or summation",
                   v);
      iarg += 2;
    } else if (kw == "viscosity") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid viscosity", error);
      const std::string v = arg[iarg + 1];
      if (v == "morris") viscosity_mode = MORRIS_VISCOSITY;
      else if (v == "none") viscosity_mode = NO_VISCOSITY;
      else
        error->all(FLERR, "Unknown viscosity '{}' in pair_style sphgrid: use morris or none", v);
      iarg += 2;
    } else if (kw == "eta") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid eta", error);
      eta = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(eta > 0.0) || eta > 0.5)
        error->all(FLERR, "pair_style sphgrid eta {}: the viscous regularisation eta/h must be in "
                   "(0, 0.5] (default 0.01; Morris et al. 1997 used 0.1)", arg[iarg + 1]);
      iarg += 2;
    } else if (kw == "artificial") {
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid artificial", error);
      av_alpha = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      av_beta = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (av_alpha < 0.0 || av_beta < 0.0)
        error->all(FLERR,
                   "pair_style sphgrid artificial alpha {} beta {}: both must be >= 0 "
                   "(typical: alpha 0.01 to 0.1, beta 0)",
                   av_alpha, av_beta);
      iarg += 3;
    } else if (kw == "wall") {
      if (iarg + 4 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid wall", error);
      delete[] wallgroup_name;
      wallgroup_name = utils::strdup(arg[iarg + 1]);
      if (strcmp(arg[iarg + 2], "adami") != 0)
        error->all(FLERR, "Unknown wall model '{}' in pair_style sphgrid: use adami", arg[iarg + 2]);
      const std::string slip = arg[iarg + 3];
      if (slip == "noslip") wall_mode = ADAMI_NOSLIP;
      else if (slip == "freeslip") wall_mode = ADAMI_FREESLIP;
      else
        error->all(FLERR, "Unknown wall condition '{}' in pair_style sphgrid: use noslip or freeslip",
                   slip);
      iarg += 4;
    } else if (kw == "accel") {
      if (iarg + 4 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid accel", error);
      for (int k = 0; k < 3; k++) wall_accel[k] = utils::numeric(FLERR, arg[iarg + 1 + k], false, lmp);
      iarg += 4;
    } else if (kw == "bins") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid bins", error);
      const std::string v = arg[iarg + 1];
      if (v == "paper") bins_mode = BINS_PAPER;
      else if (v == "lammps") bins_mode = BINS_LAMMPS;
      else error->all(FLERR, "Unknown bins '{}' in pair_style sphgrid: use paper or lammps", v);
      iarg += 2;
    } else if (kw == "eps") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid eps", error);
      eps = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (eps < 0.0 || eps > 1.0)
        error->all(FLERR, "pair_style sphgrid eps {} is out of range: use 0 <= eps <= 1 (default 0.01)",
                   eps);
      iarg += 2;
    } else if (kw == "prune") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid prune", error);
      const std::string v = arg[iarg + 1];
      if (v == "auto") prune_mode = PRUNE_AUTO;
      else if (v == "no") prune_mode = PRUNE_NO;
      else {
        prune_mode = PRUNE_MARGIN;
        prune_user = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(prune_user > 0.0))
          error->all(FLERR, "pair_style sphgrid prune {}: the margin must be a distance > 0 (or auto, "
                     "or no)", v);
      }
      iarg += 2;
    } else
      error->all(FLERR,
                 "Unknown pair_style sphgrid keyword '{}': use density, viscosity, eta, "
                 "artificial, wall, accel, bins, eps or prune",
                 kw);
  }
  if (wall_mode == NO_WALL && (wall_accel[0] != 0.0 || wall_accel[1] != 0.0 || wall_accel[2] != 0.0))
    error->all(FLERR, "pair_style sphgrid accel is the body acceleration of the Adami wall "
                      "pressure: it needs the wall keyword");
}

/* ----------------------------------------------------------------------
   pair_coeff I I tait rho0 c0 gamma [pb P] [mu MU]
   pair_coeff I I linear rho0 c0 [pb P] [mu MU]
   A material is per type: I and J must name the same type or range.
------------------------------------------------------------------------- */

void PairSPHGrid::coeff(int narg, char **arg)
{
  if (!allocated) allocate();
  if (narg < 3)
    error->all(FLERR, "Incorrect args for pair coefficients: use pair_coeff I I tait rho0 c0 gamma "
                      "[pb P] [mu MU] or pair_coeff I I linear rho0 c0 [pb P] [mu MU]");

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  if (ilo != jlo || ihi != jhi)
    error->all(FLERR,
               "pair_coeff {} {}: pair sphgrid sets a material per particle type; give the same "
               "type or range twice (pair_coeff 2 2 ..., pair_coeff * * ...): unlike types "
               "interact through their own materials",
               arg[0], arg[1]);

  Material m;
  const std::string eos = arg[2];
  int iarg;
  if (eos == "tait") {
    if (narg < 6) utils::missing_cmd_args(FLERR, "pair_coeff tait (rho0 c0 gamma)", error);
    m.eos = Material::TAIT;
    m.rho0 = utils::numeric(FLERR, arg[3], false, lmp);
    m.c0 = utils::numeric(FLERR, arg[4], false, lmp);
    m.gamma = utils::numeric(FLERR, arg[5], false, lmp);
    iarg = 6;
  } else if (eos == "linear") {
    if (narg < 5) utils::missing_cmd_args(FLERR, "pair_coeff linear (rho0 c0)", error);
    m.eos = Material::LINEAR;
    m.rho0 = utils::numeric(FLERR, arg[3], false, lmp);
    m.c0 = utils::numeric(FLERR, arg[4], false, lmp);
    iarg = 5;
  } else
    error->all(FLERR, "Unknown equation of state '{}' in pair_coeff for pair sphgrid: use tait or "
               "linear", eos);

  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_coeff " + kw, error);
    if (kw == "pb") m.pb = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    else if (kw == "mu") m.mu = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    else error->all(FLERR, "Unknown pair_coeff keyword '{}' for pair sphgrid: use pb or mu", kw);
    iarg += 2;
  }

  if (!(m.rho0 > 0.0))
    error->all(FLERR, "pair_coeff {} {}: reference density rho0 = {} must be > 0", arg[0], arg[1],
               m.rho0);
  if (!(m.c0 > 0.0))
    error->all(FLERR, "pair_coeff {} {}: sound speed c0 = {} must be > 0", arg[0], arg[1], m.c0);
  if (m.eos == Material::TAIT && !(m.gamma > 0.0))
    error->all(FLERR, "pair_coeff {} {}: Tait exponent gamma = {} must be > 0 (7 for water)", arg[0],
               arg[1], m.gamma);
  if (!(m.mu >= 0.0))
    error->all(FLERR, "pair_coeff {} {}: dynamic viscosity mu = {} must be >= 0", arg[0], arg[1],
               m.mu);
  m.finish();
  if (!(std::isfinite(m.B) && m.B > 0.0 && std::isfinite(m.c0 * m.c0 * m.rho0)))
    error->all(FLERR, "pair_coeff {} {}: rho0 = {} and c0 = {} give the stiffness c0^2 rho0{} = {}, "
               "which is not a positive number in double precision: give rho0 and c0 in the deck's "
               "units at physical sizes", arg[0], arg[1], m.rho0, m.c0,
               m.eos == Material::TAIT ? " / gamma" : "", m.B);

  for (int i = ilo; i <= ihi; i++) {
    mat[i] = m;
    for (int j = MAX(jlo, i); j <= jhi; j++) setflag[i][j] = 1;
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHGrid::init_style()
{
  kern.dim = domain->dimension;

  auto fixes = modify->get_fix_by_style("^sphgrid$");
  if (fixes.size() != 1)
    error->all(FLERR,
               "pair_style sphgrid needs exactly one fix sphgrid, which holds the SPH state "
               "(found {}): add e.g. 'fix sph fluid sphgrid h 0.01'",
               fixes.size());
  fix = dynamic_cast<FixSPHGrid *>(fixes[0]);

  for (int i = 1; i <= atom->ntypes; i++)
    if (!mat[i].is_set())
      error->all(FLERR, "pair sphgrid: particle type {} has no material: add pair_coeff {} {} ...",
                 i, i, i);

  if (wall_mode != NO_WALL) {
    wallgroup = group->find(wallgroup_name);
    if (wallgroup < 0)
      error->all(FLERR, "pair_style sphgrid wall group '{}' does not exist: define it with the "
                 "group command before the run", wallgroup_name);
    wallbit = group->bitmask[wallgroup];
    bigint overlap = 0, local = 0;
    for (int i = 0; i < atom->nlocal; i++)
      if ((atom->mask[i] & wallbit) && (atom->mask[i] & fix->groupbit)) local++;
    MPI_Allreduce(&local, &overlap, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (overlap && comm->me == 0)
      error->warning(FLERR, "pair sphgrid: {} particles of wall group '{}' are also in the group of "
                     "fix sphgrid and are integrated as fluid", overlap, wallgroup_name);
  } else {
    wallgroup = -1;
    wallbit = 0;
  }

  // ghost particles need their velocities for the viscous and continuity terms
  if (!comm->ghost_velocity) {
    comm->ghost_velocity = 1;
    if (comm->me == 0)
      utils::logmesg(lmp, "pair sphgrid: ghost atoms need velocities, so comm_modify vel is set to yes\n");
  }

  fix->init_state(this);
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

  h_statistics();

  neighbor->add_request(this);

  // The paper's grid: cells of side kappa h_max (1 + eps) and a stencil of the
  // own and adjacent cells. LAMMPS's stencil must cover the list cut-off
  // kappa h_max + skin, so the neighbor skin plays the part of the paper's
  // margin: the cell is kappa h_max (1 + max(eps, skin / (kappa h_max))) and
  // the stencil stays 3^d.
  const double cutoff = kern.support() * h_max;
  const double eps_eff = MAX(eps, neighbor->skin / cutoff);
  const bool user_bins = neighbor->binsizeflag && neighbor->binsize_user != binsize_set;
  std::string how;
  if (neighbor->style == Neighbor::NSQ) {
    how = "brute-force search (neighbor nsq), no bins";
  } else if (neighbor->style == Neighbor::MULTI) {
    // LAMMPS bins each collection by its own cut-off (the per-type h below)
    if (binsize_set > 0.0 && neighbor->binsizeflag && neighbor->binsize_user == binsize_set)
      neighbor->binsizeflag = 0;
    binsize_set = 0.0;
    how = "neighbor multi: bins and stencils per collection, from the per-type cut-offs";
  } else if (bins_mode == BINS_PAPER && !user_bins) {
    const double bin = cutoff * (1.0 + eps_eff);
    neighbor->binsizeflag = 1;
    neighbor->binsize_user = binsize_set = bin;
    how = fmt::format("the paper's grid: bins of side kappa h_max (1 + eps) = {:.8g} with eps = {:.4g}{}, "
                      "own and adjacent bins searched", bin, eps_eff,
                      eps_eff > eps ? " (the neighbor skin over kappa h_max)" : "");
  } else if (user_bins) {
    how = fmt::format("neighbor bins of side {:.8g} set by neigh_modify binsize", neighbor->binsize_user);
  } else {
    if (binsize_set > 0.0) neighbor->binsizeflag = 0;
    binsize_set = 0.0;
    how = "LAMMPS's default bins (half the list cut-off)";
  }
  if (comm->me == 0)
    utils::logmesg(lmp, "pair sphgrid: kernel {} ({}d), h_max {:.8g}, cut-off {:.8g}; {}\n",
                   kern.name(), kern.dim, h_max, cutoff, how);
  if (neighbor->style != Neighbor::NSQ) warn_search_cost();
}

/* ----------------------------------------------------------------------
   h over all ranks: h_max sizes the ghost cut-off and the paper's cell, the
   largest h of each type sizes that type's pair cut-offs
------------------------------------------------------------------------- */

void PairSPHGrid::h_statistics()
{
  const int ntypes = atom->ntypes;
  const double *h = fix->h();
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

  h_max = 0.0;
  h_min = BIG;
  double hsum = 0.0, count = 0.0;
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
  h_mean = hsum / count;
  // a type without particles gets h_max, so that particles given that type
  // later cannot miss pairs
  for (int t = 1; t <= ntypes; t++) {
    htype[t] = sum_all[2 * t + 1] > 0.0 ? ext_all[2 * t] : h_max;
    htype_mean[t] = sum_all[2 * t + 1] > 0.0 ? sum_all[2 * t] / sum_all[2 * t + 1] : h_max;
  }
}

/* ----------------------------------------------------------------------
   A neighbour search binned for h_max makes every particle scan the cells of
   the largest h: about ((kappa h_max + skin) / (kappa h + skin))^d times the
   candidates its own h needs. Warn when that factor exceeds 4 and name the
   remedy: LAMMPS's neighbor multi bins each type by its own cut-off.
------------------------------------------------------------------------- */

void PairSPHGrid::warn_search_cost()
{
  if (comm->me != 0) return;
  const double kappa = kern.support(), skin = neighbor->skin;
  const int d = domain->dimension;
  auto factor = [&](double hbig, double htyp) {
    return pow((kappa * hbig + skin) / (kappa * htyp + skin), d);
  };
  constexpr double WORTH_WARNING = 4.0;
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

/* ---------------------------------------------------------------------- */

double PairSPHGrid::init_one(int i, int j)
{
  // pairs interact within kappa hbar, hbar = (h_i + h_j) / 2 <= the mean of the
  // two types' largest h
  return kern.support() * 0.5 * (htype[i] + htype[j]);
}

/* ---------------------------------------------------------------------- */

bool PairSPHGrid::column_used(int c) const
{
  switch (c) {
    case CC:
      return av_alpha > 0.0 || av_beta > 0.0;
    case CVVX:    // the viscous velocity: with walls the loops read it for every pair
    case CVVY:
    case CVVZ:
    case CWALL:
      return wall_mode != NO_WALL;
    case CZ:
    case CZM:
    case CVZ:
    case CSUM2:    // the z forces; in 2d the density loops use CSUM0 only
      return domain->dimension == 3;
    default:
      return true;
  }
}

// true where the columns were (re)allocated
bool PairSPHGrid::grow(int n)
{
  int used = 0, set = 0;
  for (int c = 0; c < NCOLUMNS; c++)
    if (column_used(c)) {
      used++;
      set |= 1 << c;
    }
  // (a new pair_style may have changed the set of columns in use)
  if (n <= nmax && colstore && set == columns_set) return false;
  nmax = atom->nmax > n ? atom->nmax : n;
  columns_set = set;
  memory->destroy(colstore);
  const bigint len = nmax + LANES;
  memory->create(colstore, (used + 1) * len, "pair:col");
  // all zeros: the zero column, and the sum columns, which every pass leaves
  // zero (symmetric_pair_sum(), eval_forces())
  double *const zero = colstore + used * len;
  for (bigint k = 0; k < (used + 1) * len; k++) colstore[k] = 0.0;
  int next = 0;
  for (int c = 0; c < NCOLUMNS; c++) col[c] = column_used(c) ? colstore + (next++) * len : zero;
  if (wall_mode != NO_WALL) {
    memory->destroy(wallsum);
    memory->destroy(vwall);
    memory->create(wallsum, nmax, 8, "pair:wallsum");
    memory->create(vwall, nmax, 3, "pair:vwall");
  }
  return true;
}

/* ---------------------------------------------------------------------- */

void PairSPHGrid::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  const int nall = atom->nlocal + atom->nghost;
  // (grow() also reallocates when a new pair_style changed the columns in use)
  if (nall > nmax || !colstore || (wall_mode != NO_WALL && !wallsum)) nmax = 0;
  const bool reallocated = grow(nall);

  // the pair loops without m_j, where all particles share one mass and viscosity
  one_mass_term = find_one_mass();

  const bool rebuilt = win_ncalls != neighbor->ncalls;
  if (rebuilt) {
    build_windows();
    nrebuild++;
    list_life = list_step >= 0 ? update->ntimestep - list_step : -1;
    list_step = update->ntimestep;
  }
  // the drift since the last prune is measured as the columns are filled
  const bool fresh = rebuilt || update->setupflag;
  const bool track = prune_mode != PRUNE_NO && !fresh && drift_tracked && nall <= xprune_len;
  // the mass, viscosity and h of an atom index change only where the atoms
  // were exchanged or sorted, i.e. at a list build, unless masses are per
  // atom or h varies
  const bool constants = fresh || reallocated || atom->rmass || h_min != h_max;
  prepare_particles(nall, track, constants);
  prune_if_needed(fresh, track);
  if (rebuilt && update->setupflag) window_statistics();
  if (!update->setupflag) nsteps_run++;

  // rho^{n+1}: by summation, or the continuity rate at this step's midpoint,
  // which fix sphgrid adds to rho (rho^{n+1} = rho^n + dt drho/dt); then the
  // ghosts' densities
  if (density_mode == SUMMATION_DENSITY) density_summation();
  else {
    density_rate();
    fix->advance_density();
  }
  stage = COMM_RHO;
  comm->forward_comm(this, 1);
  prepare_state(nall);
  if (wall_mode != NO_WALL) wall_state();
  forces();

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   per-particle quantities of the pair loop, for owned and ghost particles
------------------------------------------------------------------------- */

void PairSPHGrid::prepare_particles(int n, bool track, bool constants)
{
  const bool d3 = domain->dimension == 3;
  if (track) last_drift = d3 ? fill_columns<3, true>(n) : fill_columns<2, true>(n);
  else d3 ? fill_columns<3, false>(n) : fill_columns<2, false>(n);
  if (constants) {
    const double *h = fix->h();
    const int *type = atom->type;
    const double *rmass = atom->rmass, *mass = atom->mass;
    double *const H = col[CH], *const M = col[CM], *const MU = col[CMU];
    for (int i = 0; i < n; i++) {
      H[i] = h[i];
      M[i] = rmass ? rmass[i] : mass[type[i]];
      MU[i] = mat[type[i]].mu;
    }
  }

  double **v = atom->v;
  const int *mask = atom->mask;
  double *const *c = col;
  // with walls the viscous term reads the viscous velocity, v but for the
  // wall particles of no-slip walls (wall_state())
  if (wall_mode != NO_WALL)
    for (int i = 0; i < n; i++) {
      for (int k = 0; k < 3; k++) c[CVVX + k][i] = v[i][k];
      c[CWALL][i] = (mask[i] & wallbit) ? 1.0 : 0.0;
    }
  // a window's lanes past the last particle read zeros
  for (int k = 0; k < NCOLUMNS; k++)
    if (column_used(k))
      for (int i = n; i < n + LANES; i++) c[k][i] = 0.0;
}

// position, velocity and midpoint columns; with DRIFT,
// the drift since the last prune (prune_if_needed()) as they are written
template <int DIM, bool DRIFT> double PairSPHGrid::fill_columns(int n)
{
  if (n == 0) return 0.0;
  const double *const x = &atom->x[0][0], *const v = &atom->v[0][0];
  const double *h = fix->h();
  // the continuity rate's midpoint x^{n+1/2} = x^{n+1} - dt/2 v^{n+1/2}
  // (at set-up no step is taken: the current positions)
  const double half_dt = update->setupflag ? 0.0 : 0.5 * update->dt;
  // (local pointers: a member read in the loop keeps it scalar)
  double *cx[3], *cv[3], *cxm[3];
  const double *x0[3];
  for (int k = 0; k < 3; k++) {
    cx[k] = col[CX + k];
    cv[k] = col[CVX + k];
    cxm[k] = col[CXM + k];
    x0[k] = xprune + k * xprune_len;
  }
  // (with one h for all, the loops use h_max, not a particle's h: its
  // change is h - h, 0)
  const double *const H0 = h_min != h_max ? xprune + DIM * xprune_len : h;
  double d2 = 0.0, dh = 0.0;
#pragma omp simd reduction(max : d2, dh)
  for (int i = 0; i < n; i++) {
    double a = 0.0, b = 0.0;
    for (int k = 0; k < DIM; k++) {
      const double xk = x[3 * i + k], vk = v[3 * i + k], xm = xk - half_dt * vk;
      cx[k][i] = xk;
      cv[k][i] = vk;
      cxm[k][i] = xm;
      if (DRIFT) {
        const double d = xk - x0[k][i], m = xm - x0[k][i];
        a += d * d;
        b += m * m;
      }
    }
    if (DRIFT) {
      const double e = fabs(h[i] - H0[i]);
      d2 = d2 > a ? d2 : a;
      d2 = d2 > b ? d2 : b;
      dh = dh > e ? dh : e;
    }
  }
  return DRIFT ? 2.0 * sqrt(d2) + kern.support() * dh : 0.0;
}

// the pressure and what the force loop reads of the density, from rho^{n+1}
void PairSPHGrid::prepare_state(int n)
{
  density_columns(0, n, true);
}

// From the densities (and with eos, the pressures from them; else the
// pressures given): 1/rho, p/rho^2, the j side of the force loop, m p/rho^2,
// m/rho and m mu/rho, and with artificial viscosity the sound speed, of
// particles from .. to - 1, in one pass.
void PairSPHGrid::density_columns(int from, int to, bool eos)
{
  // one Tait material for all, of a whole gamma (water's 7): a vector loop
  if (eos && to - from > 1 && !(av_alpha > 0.0 || av_beta > 0.0)) {
    bool one = mat[1].eos == Material::TAIT;
    for (int t = 2; t <= atom->ntypes; t++)
      one = one && mat[t].eos == mat[1].eos && mat[t].rho0 == mat[1].rho0 && mat[t].B == mat[1].B &&
          mat[t].gamma == mat[1].gamma && mat[t].pb == mat[1].pb;
    // (with one mass, the force loop reads no mass-weighted columns)
    const auto gammas = std::make_integer_sequence<int, TAIT_WHOLE_GAMMA_MAX>{};
    if (one && (one_mass_term ? call_tait_columns<false>(mat[1].igamma, from, to, gammas)
                              : call_tait_columns<true>(mat[1].igamma, from, to, gammas)))
      return;
  }
  const int *type = atom->type;
  const double *rho = fix->rho();
  double *p = fix->pressure();
  double *const prho2 = col[CPRHO2], *const rhoinv = col[CRHOINV];
  const double *const m = col[CM], *const mu = col[CMU];
  double *const mprho2 = col[CMPRHO2], *const mrhoinv = col[CMRHOINV], *const mmurho = col[CMMURHO];
  for (int i = from; i < to; i++) {
    const double r = rho[i];
    if (eos) p[i] = mat[type[i]].pressure(r);
    const double ri = 1.0 / r, pr2 = p[i] * ri * ri;
    rhoinv[i] = ri;
    prho2[i] = pr2;
    mprho2[i] = m[i] * pr2;
    mrhoinv[i] = m[i] * ri;
    mmurho[i] = m[i] * ri * mu[i];
  }
  if (av_alpha > 0.0 || av_beta > 0.0)
    for (int i = from; i < to; i++) col[CC][i] = mat[type[i]].sound_speed(rho[i]);
}

// tait_density_columns<G, MASS>() for gamma = igamma in 1 .. sizeof...(G);
// false for another gamma
template <bool MASS, int... G>
bool PairSPHGrid::call_tait_columns(int igamma, int from, int to, std::integer_sequence<int, G...>)
{
  using Fn = void (PairSPHGrid::*)(int, int);
  static constexpr Fn table[] = {&PairSPHGrid::tait_density_columns<G + 1, MASS>...};
  if (igamma < 1 || igamma > (int) sizeof...(G)) return false;
  (this->*table[igamma - 1])(from, to);
  return true;
}

// density_columns() for one Tait material of exponent G: the same
// arithmetic (Material::pressure()) without a call per particle; the
// mass-weighted columns only with MASS
template <int G, bool MASS> void PairSPHGrid::tait_density_columns(int from, int to)
{
  const double B = mat[1].B, rho0 = mat[1].rho0, pb = mat[1].pb;
  const double *const rho = fix->rho();
  double *const p = fix->pressure();
  double *const prho2 = col[CPRHO2], *const rhoinv = col[CRHOINV];
  const double *const mass = col[CM], *const mu = col[CMU];
  double *const mprho2 = col[CMPRHO2], *const mrhoinv = col[CMRHOINV], *const mmurho = col[CMMURHO];
#pragma omp simd simdlen(SPHGRID_LANES)
  for (int i = from; i < to; i++) {
    const double r = rho[i];
    const double pi = B * (Material::whole_power<G>(r / rho0) - 1.0) + pb;
    const double ri = 1.0 / r, pr2 = pi * ri * ri;
    p[i] = pi;
    rhoinv[i] = ri;
    prho2[i] = pr2;
    if (MASS) {
      mprho2[i] = mass[i] * pr2;
      mrhoinv[i] = mass[i] * ri;
      mmurho[i] = mass[i] * ri * mu[i];
    }
  }
}

SPHGRID_INLINE inline PairSPHGrid::Particle PairSPHGrid::particle(int i) const
{
  Particle q;
  q.x[0] = col[CX][i];
  q.x[1] = col[CY][i];
  q.z = col[CZ][i];
  q.v[0] = col[CVX][i];
  q.v[1] = col[CVY][i];
  q.vz = col[CVZ][i];
  q.m = col[CM][i];
  q.prho2 = col[CPRHO2][i];
  q.rhoinv = col[CRHOINV][i];
  q.mu = col[CMU][i];
  q.h = col[CH][i];
  q.c = col[CC][i];
  q.xm[0] = col[CXM][i];
  q.xm[1] = col[CYM][i];
  q.zm = col[CZM][i];
  q.vv[0] = col[CVVX][i];
  q.vv[1] = col[CVVY][i];
  q.vv[2] = col[CVVZ][i];
  q.wall = col[CWALL][i];
  return q;
}

void PairSPHGrid::Windows::reserve(Memory *memory, int nstart, int nwin, int nrest)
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

void PairSPHGrid::Windows::destroy(Memory *memory)
{
  memory->destroy(start);
  memory->destroy(first);
  memory->destroy(bits);
  memory->destroy(rest_start);
  memory->destroy(rest);
  start_max = win_max = rest_max = 0;
}

/* ----------------------------------------------------------------------
   the windows of the half list (see the header): per list entry, its j
   sorted (an insertion sort: LAMMPS lists them in runs ascending per bin),
   then covered from the smallest up, each window starting at the first j
   not yet covered. Built once per neighbour list build.
------------------------------------------------------------------------- */

void PairSPHGrid::build_windows()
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

void PairSPHGrid::prune_if_needed(bool fresh, bool tracked)
{
  if (prune_mode == PRUNE_NO) {
    win = &listwin;
    return;
  }
  const int nall = atom->nlocal + atom->nghost;
  const bigint step = update->ntimestep;
  if (!fresh) {
    if (!tracked) return;    // walking LAMMPS's list to its next build
    last_drift_step = step;    // last_drift: prepare_particles()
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
  const double *const X = col[CX], *const Y = col[CY], *const Z = col[CZ];
  const double *const XM = col[CXM], *const YM = col[CYM], *const ZM = col[CZM];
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
    prune_windows(margin);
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
  const double *const from[4] = {X, Y, dim == 3 ? Z : col[CH], col[CH]};
  for (int k = 0; k < dim + (h_min != h_max); k++)
    for (int i = 0; i < nall; i++) xprune[k * xprune_len + i] = from[k][i];
  nprune++;
}

// the windows of the pairs within kappa hbar + margin at the current positions
void PairSPHGrid::prune_windows(double margin)
{
  if (h_min != h_max) prune_windows<true>(margin);
  else prune_windows<false>(margin);
  prune_margin = margin;
}

// Branch-free, as the pair loops: the lanes' distances vectorise, a window's
// kept lanes become a bit mask, and windows and rest are written whether
// kept or not and counted only if kept (the stores past the end land in
// the LANES of slack that reserve() adds).
template <bool VARH> void PairSPHGrid::prune_windows(double margin)
{
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const Windows &L = listwin;
  Windows &P = prunedwin;
  // a window that keeps fewer than WINDOW_MIN pairs moves them to the rest
  P.reserve(memory, inum + 1, L.start[inum] + LANES,
            L.rest_start[inum] + (WINDOW_MIN - 1) * L.start[inum] + LANES);
  const double *const X = col[CX], *const Y = col[CY], *const Z = col[CZ], *const H = col[CH];
  const double half_kappa = 0.5 * kern.support();
  const double r_u = 2.0 * half_kappa * h_max + margin, lim_u = r_u * r_u;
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

void PairSPHGrid::window_statistics()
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
   kernel dispatch: one call per style pass, templated on dimension and shape
------------------------------------------------------------------------- */

namespace LAMMPS_NS {
struct DensityCall {
  PairSPHGrid *p;
  template <int DIM, class S> void operator()()
  {
    if (!p->uniform_h()) p->eval_density<DIM, S, true>();
    else p->eval_density<DIM, S, false>();
  }
};
struct RateCall {
  PairSPHGrid *p;
  template <int DIM, class S> void operator()() { p->call_rate<DIM, S>(); }
};
struct WallCall {
  PairSPHGrid *p;
  template <int DIM, class S> void operator()() { p->eval_wall<DIM, S>(); }
};
struct ForceCall {
  PairSPHGrid *p;
  int terms;
  template <int DIM, class S> void operator()()
  {
    p->call_forces<DIM, S>(terms, std::make_integer_sequence<int, PairSPHGrid::NTERMS>{});
  }
};
}    // namespace LAMMPS_NS

template <int DIM, class SHAPE> void PairSPHGrid::call_rate()
{
  const bool walls = wall_mode != NO_WALL, varh = h_min != h_max;
  if (one_mass_term) {
    if (walls && varh) eval_rate<DIM, SHAPE, WALL | VARIABLE_H | ONE_MASS>();
    else if (walls) eval_rate<DIM, SHAPE, WALL | ONE_MASS>();
    else if (varh) eval_rate<DIM, SHAPE, VARIABLE_H | ONE_MASS>();
    else eval_rate<DIM, SHAPE, ONE_MASS>();
  } else if (walls && varh) eval_rate<DIM, SHAPE, WALL | VARIABLE_H>();
  else if (walls) eval_rate<DIM, SHAPE, WALL>();
  else if (varh) eval_rate<DIM, SHAPE, VARIABLE_H>();
  else eval_rate<DIM, SHAPE, 0>();
}

template <int DIM, class SHAPE, int... T>
void PairSPHGrid::call_forces(int terms, std::integer_sequence<int, T...>)
{
  using Fn = void (PairSPHGrid::*)();
  static constexpr Fn table[] = {&PairSPHGrid::eval_forces<DIM, SHAPE, T>...};
  (this->*table[terms])();
}

/* ----------------------------------------------------------------------
   summation density rho_i = sum_j m_j W(r_ij, hbar), self term included
------------------------------------------------------------------------- */

void PairSPHGrid::density_summation()
{
  DensityCall call{this};
  kern.dispatch(call);
  if (force->newton_pair) {
    stage = COMM_RHO;
    comm->reverse_comm(this, 1);
  }
}

/* ----------------------------------------------------------------------
   continuity: drho_i/dt = sum_j m_j v_ij . grad_i W_ij (Monaghan 1992,
   eq. 2.12) with v = v^{n+1/2} and the kernel at the step's midpoint
   x^{n+1/2} = x^{n+1} - dt/2 v^{n+1/2}, so that rho^{n+1} = rho^n + dt drho/dt
   is the midpoint rule (second order). Leapfrog with the velocity kicks, it
   keeps sound waves at constant amplitude for omega dt < 2; the same rate
   from the previous step's velocities, in the force pass, grows every mode
   by sqrt(1 + (omega dt)^2) per step.
------------------------------------------------------------------------- */

void PairSPHGrid::density_rate()
{
  RateCall call{this};
  kern.dispatch(call);
  if (force->newton_pair) {
    stage = COMM_DRHO;
    comm->reverse_comm(this, 1);
  }
}

/* ----------------------------------------------------------------------
   A sum over the pairs of the half list that is symmetric in i and j:
     out_i += sum_j m_j g(i, j),  out_j += m_i g(i, j)  (g(i, j) = g(j, i))
   (with add false, out is set to the sum, not added to)
   the form of the summation density (g = W_ij) and of the continuity rate
   (g = v_ij . grad_i W_ij); g(pi, pj, valid) is 0 where valid is false.
   A constant factor of every g (the kernel's factor of h, for one h) is
   left out of g and multiplies the sums instead: out_j += scale * sum.
   With newton off, a ghost j's share is left to its owner.
------------------------------------------------------------------------- */

template <bool ONE, class G>
void PairSPHGrid::symmetric_pair_sum(double *out, double scale, bool add, G &&g_in)
{
  // a local copy, whose captures the stores to S below cannot alias
  const typename std::decay<G>::type g = g_in;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const double *const M = col[CM];
  double *const S = col[CSUM0];    // zero here, and left zero
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Particle pi = particle(i);
    double acc[LANES] = {};
    for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
      // every lane computes; g is 0 for a lane without a pair
      const double gij = g(pi, j, valid);
      // (ONE: the one mass multiplies the sums, not each pair)
      acc[k] += ONE ? gij : M[j] * gij;
      // the j of one window are distinct
      S[j] += ONE ? gij : pi.m * gij;
    });
    S[i] += lane_sum(acc);
  }
  // with newton off, a ghost j's share is left to its owner (its out is 0)
  const int nout = force->newton_pair ? nall : nlocal;
  if (ONE) scale *= one_mass;
  for (int j = 0; j < nout; j++) {
    out[j] = (add ? out[j] : 0.0) + scale * S[j];
    S[j] = 0.0;
  }
  for (int j = nout; j < nall; j++) {
    if (!add) out[j] = 0.0;
    S[j] = 0.0;
  }
  for (int j = nall; j < nall + LANES; j++) S[j] = 0.0;
}

template <int DIM, class SHAPE, int TERMS> void PairSPHGrid::eval_rate()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr bool WALLS = TERMS & WALL;
  constexpr bool VARH = TERMS & VARIABLE_H;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / h_max, suppsq_u = kappa * h_max * kappa * h_max;

  // the midpoint positions x - dt/2 v (prepare_particles())
  const double *const X = col[CXM], *const Y = col[CYM], *const Z = col[CZM];
  const double *const VX = col[CVX], *const VY = col[CVY], *const VZ = col[CVZ];
  const double *const H = col[CH], *const WL = col[CWALL];

  // v_ij . grad_i W_ij at the midpoint x_ij - dt/2 v_ij (in 2d without z);
  // for one h the kernel's factor of h multiplies the sums, not each pair
  const double scale = VARH ? 1.0 : KE::gradient_scale(hinv_u);
  symmetric_pair_sum<bool(TERMS & ONE_MASS)>(fix->drho(), scale, false, [=](const Particle &pi, int j, bool valid) SPHGRID_INLINE {
    const double vx = pi.v[0] - VX[j], vy = pi.v[1] - VY[j];
    const double vz = DIM == 3 ? pi.vz - VZ[j] : 0.0;
    const double dx = pi.xm[0] - X[j], dy = pi.xm[1] - Y[j];
    const double dz = DIM == 3 ? pi.zm - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    double hinv, suppsq;
    if (VARH) {
      const double hbar = 0.5 * (pi.h + H[j]);
      hinv = 1.0 / hbar;
      suppsq = kappa * kappa * hbar * hbar;
    } else {
      hinv = hinv_u;
      suppsq = suppsq_u;
    }
    bool inside = valid & (rsq < suppsq);
    if (WALLS) inside = inside & !((pi.wall != 0.0) & (WL[j] != 0.0));
    const double F = inside ? (VARH ? KE::gradient_scale(hinv) : 1.0) * SHAPE::dfq_r(sqrt(rsq), hinv) : 0.0;
    return (DIM == 3 ? vx * dx + vy * dy + vz * dz : vx * dx + vy * dy) * F;
  });
}

template <int DIM, class SHAPE, bool VARH> void PairSPHGrid::eval_density()
{
  using KE = KernelEval<DIM, SHAPE>;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / h_max, suppsq_u = kappa * h_max * kappa * h_max;
  double *const rho = fix->rho();
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const double *const X = col[CX], *const Y = col[CY], *const Z = col[CZ];
  const double *const M = col[CM], *const H = col[CH];

  for (int i = 0; i < nall; i++) rho[i] = 0.0;
  for (int i = 0; i < nlocal; i++) rho[i] = M[i] * KE::w(0.0, 1.0 / H[i]);

  symmetric_pair_sum<false>(rho, 1.0, true, [=](const Particle &pi, int j, bool valid) SPHGRID_INLINE {
    const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
    const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    const double hbar = 0.5 * (pi.h + H[j]);
    const double hinv = VARH ? 1.0 / hbar : hinv_u;
    const bool inside = rsq < (VARH ? kappa * kappa * hbar * hbar : suppsq_u);
    const double W = inside ? KE::w_inside(sqrt(rsq), hinv) : 0.0;
    return valid ? W : 0.0;    // (valid folded into inside leaves 4 variants scalar)
  });
}

/* ----------------------------------------------------------------------
   Adami, Hu & Adams 2012: wall pressure from the fluid around each wall
   particle (eq. 27), wall density from the inverted equation of state
   (eq. 28), and the extrapolated wall velocity of the viscous term
   (eq. 22-23: 2 v_w - sum_f v_f W_wf / sum_f W_wf for no-slip)
------------------------------------------------------------------------- */

/* ----------------------------------------------------------------------
   Adami wall state: per wall particle, the sums over its fluid neighbours
   (Adami et al. 2012, eq. 27-28) give its pressure, density and velocity.
   Per fluid particle the same pass sums the wall colour
     c_w = sum_w (m_w / rho0_w) W_fw,
   the wall's volume fraction within its kernel (Shepard): at most 1/2 at a
   flat wall, 3/4 at a right-angled corner in 2d and 7/8 in 3d; above
   WALL_INSIDE the particle lies inside the wall (fix sphgrid checks it).
------------------------------------------------------------------------- */

void PairSPHGrid::wall_state()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  for (int i = 0; i < nall; i++)
    for (int k = 0; k < 8; k++) wallsum[i][k] = 0.0;

  WallCall call{this};
  kern.dispatch(call);

  if (force->newton_pair) {
    stage = COMM_WALLSUM;
    comm->reverse_comm(this, 8);
  }

  const int *mask = atom->mask, *type = atom->type;
  double **v = atom->v;
  double *rho = fix->rho(), *p = fix->pressure();
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & wallbit)) continue;
    const double *s = wallsum[i];
    const Material &m = mat[type[i]];
    if (s[0] > 0.0) {
      // (g - a_w) . sum_f rho_f r_wf W_wf; the wall's own acceleration is taken as zero
      const double gdot = wall_accel[0] * s[2] + wall_accel[1] * s[3] + wall_accel[2] * s[4];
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

  stage = COMM_WALLSTATE;
  comm->forward_comm(this, 5);

  for (int i = 0; i < nall; i++) {
    if (!(mask[i] & wallbit)) continue;
    density_columns(i, i + 1, false);
    if (wall_mode == ADAMI_NOSLIP)
      for (int k = 0; k < 3; k++) col[CVVX + k][i] = vwall[i][k];
  }
}

template <int DIM, class SHAPE> void PairSPHGrid::eval_wall()
{
  using KE = KernelEval<DIM, SHAPE>;
  const double kappa = SHAPE::kappa;
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const double *rho = fix->rho(), *p = fix->pressure(), *h = fix->h();
  const double *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const bool wi = mask[i] & wallbit;
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const bool wj = mask[j] & wallbit;
      if (wi == wj) continue;    // only wall-fluid pairs
      const int w = wi ? i : j, fl = wi ? j : i;
      const double dx = x[w][0] - x[fl][0], dy = x[w][1] - x[fl][1], dz = x[w][2] - x[fl][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double hbar = 0.5 * (h[i] + h[j]);
      const double supp = kappa * hbar;
      if (rsq >= supp * supp) continue;
      const double W = KE::w(sqrt(rsq), 1.0 / hbar);
      // the fluid particle's wall colour, sum_w V_w W_fw (column 0 of a fluid particle)
      if (newton_pair || fl < nlocal) wallsum[fl][0] += (rmass ? rmass[w] : mass[type[w]]) / mat[type[w]].rho0 * W;
      if (!(newton_pair || w < nlocal)) continue;
      double *s = wallsum[w];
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

/* ---------------------------------------------------------------------- */

// true where every particle has the same mass and viscosity (one_mass,
// one_mu): the pair loops then leave m_j out of each pair and multiply by it
// once (masses per type; per-atom masses are taken as different)
bool PairSPHGrid::find_one_mass()
{
  one_mass = one_mu = 0.0;
  if (atom->rmass || !atom->mass) return false;
  for (int t = 2; t <= atom->ntypes; t++)
    if (atom->mass[t] != atom->mass[1] || mat[t].mu != mat[1].mu) return false;
  one_mass = atom->mass[1];
  one_mu = mat[1].mu;
  return one_mass > 0.0;
}

void PairSPHGrid::forces()
{
  int terms = 0;
  if (viscosity_mode == MORRIS_VISCOSITY) {
    bool any = false;
    for (int t = 1; t <= atom->ntypes; t++) any = any || mat[t].mu > 0.0;
    if (any) terms |= VISCOSITY;
  }
  if (av_alpha > 0.0 || av_beta > 0.0) terms |= ARTIFICIAL;
  if (wall_mode != NO_WALL) terms |= WALL;
  if (h_min != h_max) terms |= VARIABLE_H;
  if (one_mass_term) terms |= ONE_MASS;

  ForceCall call{this, terms};
  kern.dispatch(call);
}

template <int DIM, class SHAPE, int TERMS> void PairSPHGrid::eval_forces()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr bool VISC = TERMS & VISCOSITY;
  constexpr bool AV = TERMS & ARTIFICIAL;
  constexpr bool WALLS = TERMS & WALL;
  constexpr bool VARH = TERMS & VARIABLE_H;
  // one mass m and viscosity mu for all: m_j = m leaves every pair term, and
  // m_j (mu_i + mu_j) / (rho_i rho_j) = m 2 mu / (rho_i rho_j)
  constexpr bool ONE = TERMS & ONE_MASS;
  const double kappa = SHAPE::kappa;

  double *const f0 = &atom->f[0][0];
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const double *const X = col[CX], *const Y = col[CY], *const Z = col[CZ];
  const double *const VX = col[CVX], *const VY = col[CVY], *const VZ = col[CVZ];
  const double *const VVX = col[CVVX], *const VVY = col[CVVY], *const VVZ = col[CVVZ];
  const double *const M = col[CM], *const RHOINV = col[CRHOINV];
  const double *const MPRHO2 = col[CMPRHO2], *const MRHOINV = col[CMRHOINV], *const MMURHO = col[CMMURHO];
  const double *const PRHO2 = col[CPRHO2];
  const double *const H = col[CH], *const CS = col[CC], *const WL = col[CWALL];
  double *const FX = col[CSUM0], *const FY = col[CSUM1], *const FZ = col[CSUM2];
  const int newton_pair = force->newton_pair;
  const double inv_ftm2v = 1.0 / force->ftm2v;
  const double freeslip = (wall_mode == ADAMI_FREESLIP) ? 1.0 : 0.0;
  const double alpha = av_alpha, beta = av_beta;
  const double visc_eta2 = eta * eta;
  // uniform h: hbar, its inverse, the support, the kernel gradient's factor
  // of h and the viscous regularisation are the same for every pair
  const double h_u = h_max, hinv_u = 1.0 / h_max, suppsq_u = kappa * h_max * kappa * h_max;
  const double gscale_u = KE::gradient_scale(hinv_u);
  const double m_j = ONE ? one_mass : 1.0, two_mu = 2.0 * one_mu;
  const double eta2hsq_u = visc_eta2 * h_max * h_max;

  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  // FX, FY, FZ: the sums of the j forces (in 2d no z), zero here and left zero

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Particle pi = particle(i);
    // force = mass * acceleration / ftm2v; with ONE, times the one m_j
    const double mi = pi.m * inv_ftm2v * m_j;
    const double mi_gscale_u = mi * gscale_u;
    const double murho_i = (ONE ? two_mu : pi.mu) * pi.rhoinv;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0;

    // One pair: the force on i (fx, fy, fz).
    // Branch-free, so that the loop below vectorises: a pair outside the
    // support (or a wall-wall pair), or a lane without a pair of the list
    // (valid false), gets F = 0 and adds nothing.
    // The j side comes weighted by m_j (the columns m p / rho^2, m / rho,
    // m mu / rho), so that m_j costs no multiplication here.
    // (captures by value: the stores to the force sums cannot alias them)
    const auto pair = [=](int j, double dx, double dy, double dz, bool valid, double &fx, double &fy,
                          double &fz) SPHGRID_INLINE {
      const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
      double hbar, hinv, suppsq, mi_gscale;
      if (VARH) {
        hbar = 0.5 * (pi.h + H[j]);
        hinv = 1.0 / hbar;
        suppsq = kappa * kappa * hbar * hbar;
        mi_gscale = mi * KE::gradient_scale(hinv);
      } else {
        hbar = h_u;
        hinv = hinv_u;
        suppsq = suppsq_u;
        mi_gscale = mi_gscale_u;
      }
      bool inside = rsq < suppsq;
      if (WALLS) inside = inside & !((pi.wall != 0.0) & (WL[j] != 0.0));    // walls do not act on walls
      // m_i grad_i W_ij = g (x_i - x_j). g comes last (after a square root
      // and the kernel's polynomial): everything else is computed beside
      // it, and g enters with one multiplication,
      //   f = g (press (x_i - x_j) + K v_ij),  press and K carrying m_j
      // (the kernel first, the select after: a select around it leaves some
      // variants scalar)
      const double dfq = SHAPE::dfq_r(sqrt(rsq), hinv);
      const double g = (valid & inside) ? mi_gscale * dfq : 0.0;

      // pressure (Monaghan 1992, eq. 3.3): - m_j (p_i/rho_i^2 + p_j/rho_j^2)
      double press = ONE ? -(pi.prho2 + PRHO2[j]) : -(pi.prho2 * M[j] + MPRHO2[j]);

      if (AV) {    // Monaghan 1992, eq. 4.1-4.2: only approaching pairs
        const double vdotr =
            (pi.v[0] - VX[j]) * dx + (pi.v[1] - VY[j]) * dy + (DIM == 3 ? (pi.vz - VZ[j]) * dz : 0.0);
        const double muij = hbar * vdotr / (rsq + 0.01 * hbar * hbar);
        const double cbar = 0.5 * (pi.c + CS[j]);
        const double rhobar_inv = 2.0 * pi.rhoinv * RHOINV[j] / (pi.rhoinv + RHOINV[j]);
        const double piij = (-alpha * cbar * muij + beta * muij * muij) * rhobar_inv;
        press -= (vdotr < 0.0 ? piij : 0.0) * (ONE ? 1.0 : M[j]);
      }

      fx = press * dx;
      fy = press * dy;
      fz = DIM == 3 ? press * dz : 0.0;

      if (VISC) {    // Morris et al. 1997, eq. 8; free-slip walls exert no shear
        const double on = WALLS ? 1.0 - freeslip * (pi.wall > WL[j] ? pi.wall : WL[j]) : 1.0;
        const double eta2hsq = VARH ? visc_eta2 * hbar * hbar : eta2hsq_u;
        // m_j (mu_i + mu_j) / (rho_i rho_j) = mu_i/rho_i m_j/rho_j + 1/rho_i m_j mu_j/rho_j
        const double mmu = ONE ? murho_i * RHOINV[j] : murho_i * MRHOINV[j] + pi.rhoinv * MMURHO[j];
        const double K = on * mmu * rsq / (rsq + eta2hsq);
        // without walls the viscous velocity is the velocity (values, not a
        // pointer to either column: a pointer select keeps GCC from
        // vectorising the loop)
        fx += K * (WALLS ? pi.vv[0] - VVX[j] : pi.v[0] - VX[j]);
        fy += K * (WALLS ? pi.vv[1] - VVY[j] : pi.v[1] - VY[j]);
        if (DIM == 3) fz += K * (WALLS ? pi.vv[2] - VVZ[j] : pi.vz - VZ[j]);
      }

      fx *= g;
      fy *= g;
      fz *= g;
    };

    if (!evflag) {
      double accx[LANES] = {}, accy[LANES] = {}, accz[LANES] = {};
      for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
        double fx, fy, fz;
        pair(j, pi.x[0] - X[j], pi.x[1] - Y[j], DIM == 3 ? pi.z - Z[j] : 0.0, valid, fx, fy, fz);
        accx[k] += fx;
        accy[k] += fy;
        // the j of one window are distinct, so the updates of its sums do
        // not conflict
        FX[j] -= fx;
        FY[j] -= fy;
        if (DIM == 3) {
          accz[k] += fz;
          FZ[j] -= fz;
        }
      });
      fxi = lane_sum(accx);
      fyi = lane_sum(accy);
      if (DIM == 3) fzi = lane_sum(accz);
    } else {
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
        const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
        double fx, fy, fz;
        pair(j, dx, dy, dz, true, fx, fy, fz);
        fxi += fx;
        fyi += fy;
        fzi += fz;
        if (newton_pair || j < nlocal) {
          f0[3 * j] -= fx;
          f0[3 * j + 1] -= fy;
          f0[3 * j + 2] -= fz;
        }
        ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, dx, dy, dz);
      }
    }
    f0[3 * i] += fxi;
    f0[3 * i + 1] += fyi;
    f0[3 * i + 2] += fzi;
  }

  // with newton off, a ghost j's share is computed by its owner
  if (!evflag) {
    const int nout = newton_pair ? nall : nlocal;
    for (int j = 0; j < nout; j++) {
      f0[3 * j] += FX[j];
      f0[3 * j + 1] += FY[j];
      if (DIM == 3) f0[3 * j + 2] += FZ[j];
      FX[j] = FY[j] = 0.0;
      if (DIM == 3) FZ[j] = 0.0;
    }
    for (int j = nout; j < nall + LANES; j++) {
      FX[j] = FY[j] = 0.0;
      if (DIM == 3) FZ[j] = 0.0;
    }
  }
}

/* ---------------------------------------------------------------------- */

int PairSPHGrid::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  const double *rho = fix->rho();
  int m = 0;
  if (stage == COMM_RHO) {
    for (int k = 0; k < n; k++) buf[m++] = rho[list[k]];
  } else if (stage == COMM_WALLSTATE) {
    const double *p = fix->pressure();
    for (int k = 0; k < n; k++) {
      const int j = list[k];
      buf[m++] = rho[j];
      buf[m++] = p[j];
      buf[m++] = vwall[j][0];
      buf[m++] = vwall[j][1];
      buf[m++] = vwall[j][2];
    }
  }
  return m;
}

void PairSPHGrid::unpack_forward_comm(int n, int first, double *buf)
{
  double *rho = fix->rho();
  const int last = first + n;
  int m = 0;
  if (stage == COMM_RHO) {
    for (int i = first; i < last; i++) rho[i] = buf[m++];
  } else if (stage == COMM_WALLSTATE) {
    double *p = fix->pressure();
    for (int i = first; i < last; i++) {
      rho[i] = buf[m++];
      p[i] = buf[m++];
      vwall[i][0] = buf[m++];
      vwall[i][1] = buf[m++];
      vwall[i][2] = buf[m++];
    }
  }
}

int PairSPHGrid::pack_reverse_comm(int n, int first, double *buf)
{
  const int last = first + n;
  int m = 0;
  if (stage == COMM_RHO) {
    const double *rho = fix->rho();
    for (int i = first; i < last; i++) buf[m++] = rho[i];
  } else if (stage == COMM_DRHO) {
    const double *drho = fix->drho();
    for (int i = first; i < last; i++) buf[m++] = drho[i];
  } else if (stage == COMM_WALLSUM) {
    for (int i = first; i < last; i++)
      for (int k = 0; k < 8; k++) buf[m++] = wallsum[i][k];
  }
  return m;
}

void PairSPHGrid::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  if (stage == COMM_RHO) {
    double *rho = fix->rho();
    for (int k = 0; k < n; k++) rho[list[k]] += buf[m++];
  } else if (stage == COMM_DRHO) {
    double *drho = fix->drho();
    for (int k = 0; k < n; k++) drho[list[k]] += buf[m++];
  } else if (stage == COMM_WALLSUM) {
    for (int k = 0; k < n; k++)
      for (int c = 0; c < 8; c++) wallsum[list[k]][c] += buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

void *PairSPHGrid::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "hmax") == 0) return (void *) &h_max;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

/* ----------------------------------------------------------------------
   end of a run: how often the windows were pruned
------------------------------------------------------------------------- */

void PairSPHGrid::finish()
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

/* ---------------------------------------------------------------------- */

double PairSPHGrid::memory_usage()
{
  double bytes = Pair::memory_usage();
  bytes += (double) NCOLUMNS * (nmax + LANES) * sizeof(double);
  for (const Windows *w : {&listwin, &prunedwin})
    bytes += 2.0 * w->start_max * sizeof(int) + (double) w->win_max * (sizeof(int) + 1) +
        (double) w->rest_max * sizeof(int);
  bytes += (domain->dimension + 1.0) * xprune_len * sizeof(double);
  if (wallsum) bytes += 11.0 * nmax * sizeof(double);
  return bytes;
}
