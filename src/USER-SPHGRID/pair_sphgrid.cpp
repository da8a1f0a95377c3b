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
     231 (2012) 7057, eq. 22-23 and 27-28;
   - optional delta-SPH density diffusion in the continuity rate
     (sphgrid_diffusion.h: Molteni & Colagrossi 2009, Antuono et al. 2010
     and 2012, Fourtakas et al. 2019) and particle shifting after the forces
     (sphgrid_shifting.h: Sun et al. 2017).
   Each optional term is a template bit of the pair loop (sphgrid_terms.h):
   a term a deck does not switch on is not compiled into the loop it runs.
   This file: the keywords, init, the order of the passes of a step,
   communication and extract; the loops are in sphgrid_loops.cpp.
------------------------------------------------------------------------- */

#include "pair_sphgrid.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_sphgrid.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "sphgrid_terms.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace SPHGrid;

// the largest shifting coefficient A: 5 times Sun et al. 2017's
static constexpr double SHIFT_A_MAX = 20.0;

/* ---------------------------------------------------------------------- */

PairSPHGrid::PairSPHGrid(LAMMPS *lmp) :
    Pair(lmp), grid(lmp), columns(lmp), windows(lmp), walls(lmp), diffusion(lmp), shifting(lmp), transport(lmp),
    shift_spacing(0.0), fix(nullptr), stage(COMM_RHO), terms(0), one_mass(0.0), one_mu(0.0)
{
  single_enable = 0;
  restartinfo = 0;
  one_coeff = 0;
  manybody_flag = 0;
  comm_forward = Walls::NSTATE;    // the most of a stage: the wall state
  // the most of a reverse stage: the sums of the shifting (3d), or the wall sums
  comm_reverse = SumColumns::NMAX > Walls::NSUM ? SumColumns::NMAX : Walls::NSUM;
}

/* ---------------------------------------------------------------------- */

PairSPHGrid::~PairSPHGrid()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
  }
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
  model.material.assign(n + 1, Material());
  model.h_max_type.assign(n + 1, 0.0);
  model.h_mean_type.assign(n + 1, 0.0);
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
  model.kernel = Kernel(kt, domain->dimension);

  // the defaults, so that a second pair_style command starts afresh
  set = Settings();
  double &av_alpha = set.av_alpha, &av_beta = set.av_beta, &eta = set.eta, &eps = set.eps;
  double *const wall_accel = set.walls.accel;

  int iarg = 1;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "density") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid density", error);
      const std::string v = arg[iarg + 1];
      if (v == "continuity") set.density = Model::CONTINUITY;
      else if (v == "summation") set.density = Model::SUMMATION;
      else
        error->all(FLERR, "Unknown density '{}' in pair_style sphgrid: use continuity or summation",
                   v);
      iarg += 2;
    } else if (kw == "viscosity") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid viscosity", error);
      const std::string v = arg[iarg + 1];
      if (v == "morris") set.viscosity = MORRIS_VISCOSITY;
      else if (v == "none") set.viscosity = NO_VISCOSITY;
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
      set.walls.group = arg[iarg + 1];
      if (strcmp(arg[iarg + 2], "adami") != 0)
        error->all(FLERR, "Unknown wall model '{}' in pair_style sphgrid: use adami", arg[iarg + 2]);
      const std::string slip = arg[iarg + 3];
      if (slip == "noslip") set.walls.mode = Walls::NOSLIP;
      else if (slip == "freeslip") set.walls.mode = Walls::FREESLIP;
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
      if (v == "paper") set.bins = Grid::PAPER;
      else if (v == "lammps") set.bins = Grid::LAMMPS_DEFAULT;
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
      if (v == "auto") set.prune = NeighborWindows::PRUNE_AUTO;
      else if (v == "no") set.prune = NeighborWindows::PRUNE_NO;
      else {
        set.prune = NeighborWindows::PRUNE_MARGIN;
        set.prune_margin = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
        if (!(set.prune_margin > 0.0))
          error->all(FLERR, "pair_style sphgrid prune {}: the margin must be a distance > 0 (or auto, "
                     "or no)", v);
      }
      iarg += 2;
    } else if (kw == "diffusion") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid diffusion", error);
      if (!Diffusion::parse(arg[iarg + 1], set.diffusion.kind))
        error->all(FLERR, "Unknown density diffusion '{}' in pair_style sphgrid: use molteni, "
                   "antuono, fourtakas or none", arg[iarg + 1]);
      if (set.diffusion.kind == Diffusion::NONE) {
        iarg += 2;
        continue;
      }
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid diffusion (delta)", error);
      set.diffusion.delta = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(set.diffusion.delta > 0.0) || set.diffusion.delta > 1.0)
        error->all(FLERR, "pair_style sphgrid diffusion {} delta {}: delta must be in (0, 1] "
                   "(0.1 is the usual value, Antuono et al. 2010)", arg[iarg + 1], arg[iarg + 2]);
      iarg += 3;
    } else if (kw == "shifting") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid shifting", error);
      if (!Shifting::parse(arg[iarg + 1], set.shifting.kind))
        error->all(FLERR, "Unknown particle shifting '{}' in pair_style sphgrid: use sun or none",
                   arg[iarg + 1]);
      if (set.shifting.kind == Shifting::NONE) {
        iarg += 2;
        continue;
      }
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid shifting sun (A)", error);
      set.shifting.A = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      if (!(set.shifting.A > 0.0) || set.shifting.A > SHIFT_A_MAX)
        error->all(FLERR, "pair_style sphgrid shifting sun A {}: A must be in (0, {}] (4 is Sun "
                   "et al. 2017's shift; doc/src/pair_sphgrid.rst)", arg[iarg + 2], SHIFT_A_MAX);
      iarg += 3;
      // optional: surface yes/no, max F
      while (iarg < narg) {
        const std::string sub = arg[iarg];
        if (sub != "surface" && sub != "max") break;
        if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid shifting sun A " + sub, error);
        if (sub == "surface") set.shifting.surface = utils::logical(FLERR, arg[iarg + 1], false, lmp);
        else {
          set.shifting.max = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
          if (!(set.shifting.max > 0.0) || set.shifting.max > 1.0)
            error->all(FLERR, "pair_style sphgrid shifting sun max {}: the cap of a step's shift is a "
                       "fraction of the mean particle spacing in (0, 1] (0.1 in examples/cavity)",
                       arg[iarg + 1]);
        }
        iarg += 2;
      }
      if (!set.shifting.surface && set.shifting.max == 0.0)
        error->all(FLERR, "pair_style sphgrid shifting sun ... surface no needs a cap, max F: without "
                   "the free-surface test the shift at the edge of a void or a surface is not bounded "
                   "(e.g. shifting sun 10 surface no max 0.1)");
    } else if (kw == "transport") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid transport", error);
      set.transport.pb = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(set.transport.pb > 0.0))
        error->all(FLERR, "pair_style sphgrid transport {}: the background pressure p_b must be > 0 "
                   "(in units of rho0 c0^2; Adami et al. 2013 use 1)", arg[iarg + 1]);
      iarg += 2;
      // optional: correct yes/no
      if (iarg < narg && std::string(arg[iarg]) == "correct") {
        if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style sphgrid transport P correct", error);
        set.transport.correct = utils::logical(FLERR, arg[iarg + 1], false, lmp);
        iarg += 2;
      }
    } else
      error->all(FLERR,
                 "Unknown pair_style sphgrid keyword '{}': use density, viscosity, eta, "
                 "artificial, wall, accel, diffusion, shifting, transport, bins, eps or prune",
                 kw);
  }
  if (set.walls.mode == Walls::NONE && set.diffusion.kind != Diffusion::FOURTAKAS &&
      (wall_accel[0] != 0.0 || wall_accel[1] != 0.0 || wall_accel[2] != 0.0))
    error->all(FLERR, "pair_style sphgrid accel is the body acceleration of the Adami wall "
                      "pressure and of diffusion fourtakas: it needs the wall keyword or "
                      "diffusion fourtakas");
  if (set.diffusion.kind != Diffusion::NONE && set.density != Model::CONTINUITY)
    error->all(FLERR, "pair_style sphgrid diffusion {} is a term of the continuity equation: it "
               "needs density continuity (the default), not density summation",
               Diffusion::name_of(set.diffusion.kind));
  if (set.transport.pb > 0.0 && set.shifting.kind != Shifting::NONE)
    error->all(FLERR, "pair_style sphgrid transport and shifting both move the particles off the "
               "flow to regularise them: use one of them");
  diffusion.set(set.diffusion);
  shifting.set(set.shifting);
  transport.set(set.transport);
  model.density = set.density;
  walls.set(set.walls);
  windows.set_prune(set.prune, set.prune_margin);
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
    model.material[i] = m;
    for (int j = MAX(jlo, i); j <= jhi; j++) setflag[i][j] = 1;
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHGrid::init_style()
{
  model.kernel.dim = domain->dimension;

  auto fixes = modify->get_fix_by_style("^sphgrid$");
  if (fixes.size() != 1)
    error->all(FLERR,
               "pair_style sphgrid needs exactly one fix sphgrid, which holds the SPH state "
               "(found {}): add e.g. 'fix sph fluid sphgrid h 0.01'",
               fixes.size());
  fix = dynamic_cast<FixSPHGrid *>(fixes[0]);

  for (int i = 1; i <= atom->ntypes; i++)
    if (!model.material[i].is_set())
      error->all(FLERR, "pair sphgrid: particle type {} has no material: add pair_coeff {} {} ...",
                 i, i, i);

  walls.init(fix->groupbit);
  model.wallbit = walls.groupbit();

  // ghost particles need their velocities for the viscous and continuity terms
  if (!comm->ghost_velocity) {
    comm->ghost_velocity = 1;
    if (comm->me == 0)
      utils::logmesg(lmp, "pair sphgrid: ghost atoms need velocities, so comm_modify vel is set to yes\n");
  }

  fix->init_state(model);
  windows.begin_run();
  grid.h_statistics(model, fix->h());
  grid.check_box(model);

  neighbor->add_request(this);

  const std::string how = grid.set_bins(model, set.bins, set.eps);
  if (comm->me == 0)
    utils::logmesg(lmp, "pair sphgrid: kernel {} ({}d), h_max {:.8g}, cut-off {:.8g}; {}\n",
                   model.kernel.name(), model.kernel.dim, model.h_max,
                   model.kernel.support() * model.h_max, how);
  grid.warn_search_cost(model);

  // (the transport velocity moves the particles through the shifting velocity of fix sphgrid)
  fix->use_shifting(shifting.on() || transport.on(), 0.0);
  // the corrections of the transport velocity take the shifting's sums, whose
  // anti-clustering part (unused there) needs a W(dx) > 0: h_min is inside every support
  if (transport.corrected()) shift_spacing = model.h_min;
  if (shifting.on()) {
    shift_spacing = shifting.spacing(model, fix->groupbit);
    fix->use_shifting(true, shifting.max_fraction() * shift_spacing);
    const double support = model.kernel.support() * model.h_min;
    if (!(shift_spacing > 0.0) || shift_spacing >= support)
      error->all(FLERR, "pair_style sphgrid shifting: the mean particle spacing (m/rho0)^(1/d) = {:.6g} "
                 "is not inside the smallest support {:.6g} (kernel {}, h_min {:.6g}): the shift's "
                 "W(dx) needs h > dx / {}", shift_spacing, support, model.kernel.name(), model.h_min,
                 model.kernel.support());
  }
  if (transport.on() && walls.on() && model.continuity() && comm->me == 0)
    error->warning(FLERR, "pair_style sphgrid transport with walls and density continuity: the "
                   "continuity density does not follow the particles' transport velocity, and in "
                   "examples/cavity the vortex comes out far too weak; use density summation there "
                   "(Adami et al. 2013), or shifting");
  if (diffusion.kind() == Diffusion::FOURTAKAS && comm->me == 0 && set.walls.accel[0] == 0.0 &&
      set.walls.accel[1] == 0.0 && set.walls.accel[2] == 0.0)
    error->warning(FLERR, "pair_style sphgrid diffusion fourtakas without accel: no hydrostatic "
                   "correction, the same as diffusion molteni; give the body acceleration with "
                   "accel gx gy gz");
}

/* ---------------------------------------------------------------------- */

double PairSPHGrid::init_one(int i, int j)
{
  // pairs interact within kappa hbar, hbar = (h_i + h_j) / 2 <= the mean of the
  // two types' largest h
  return model.kernel.support() * 0.5 * (model.h_max_type[i] + model.h_max_type[j]);
}

/* ----------------------------------------------------------------------
   one step: the columns, the windows (pruned where due), rho^{n+1}, the
   ghosts' densities, the pressures, the wall state, the forces
------------------------------------------------------------------------- */

void PairSPHGrid::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  const int nall = atom->nlocal + atom->nghost;
  // (a new pair_style may have changed the columns in use)
  const int optional = (diffusion.on() ? Columns::DIFFUSION : 0) |
      (diffusion.has_gradient() ? Columns::GRADIENT : 0) | (shifting.on() || transport.corrected() ? Columns::SHIFTING : 0);
  // (with one mass and viscosity the loops leave m_j out, and the mass-weighted columns go)
  const bool one = find_one_mass();
  const bool reallocated =
      columns.grow(nall, Columns::used_set(set.artificial(), walls.on(), domain->dimension, optional, one));
  if (walls.on() && (reallocated || !walls.allocated())) {
    walls.grow(columns.capacity());
    model.wall_colour = walls.colours();
  } else if (!walls.on()) {
    model.wall_colour = nullptr;
  }

  // this step's terms: the pair loops without m_j where all particles share
  // one mass and viscosity
  bool viscous = false;
  if (set.viscosity == MORRIS_VISCOSITY)
    for (int t = 1; t <= atom->ntypes; t++) viscous = viscous || model.material[t].mu > 0.0;
  terms = derive_terms({viscous, set.artificial(), walls.on(), !model.uniform_h(), one,
                        diffusion.on() && model.continuity(), shifting.on(), transport.on()});

  const bool rebuilt = windows.list_changed();
  if (rebuilt) windows.build(list);
  const bool fresh = rebuilt || update->setupflag;
  if (walls.on() && fresh) walls.find_pairs(list);
  const bool track = windows.tracking(fresh, nall);
  prepare_particles(nall, track, fresh || reallocated);
  windows.prune_if_needed(fresh, track, list, columns, model);
  if (rebuilt && update->setupflag) windows.statistics(list);
  if (!update->setupflag) windows.count_step();

  // rho^{n+1}: by summation, or the continuity rate at this step's midpoint,
  // which fix sphgrid adds to rho (rho^{n+1} = rho^n + dt drho/dt); then the
  // ghosts' densities
  if (!model.continuity()) density_summation();
  else {
    if (terms & DIFFUSION) diffusion_state();
    density_rate();
    fix->advance_density();
  }
  stage = COMM_RHO;
  comm->forward_comm(this, 1);
  // the pressure and what the force loop reads of the density, from rho^{n+1}
  columns.density_columns(0, nall, true, model, fix->rho(), fix->pressure(), set.artificial(),
                          terms & ONE_MASS);
  if (walls.on()) wall_state();
  if (terms & TRANSPORT) transport.sums.grow(nall);
  forces();
  // the shifting velocity of the next drift, from x^n
  if (terms & SHIFTING) shift();
  if (terms & TRANSPORT) {
    transport_velocity();
    // its velocity and density corrections, from the shifting's gradient sums
    if (transport.corrected()) shift(true);
  }

  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   what the continuity rate's density diffusion reads (sphgrid_diffusion.h):
   rho^n on the ghosts (which a reneighbouring left unset), the density and
   volume columns, and the density gradient G: Antuono's renormalised one
   (a pass of its own, the owners' shares of the ghosts' sums, G to the
   ghosts) or Fourtakas's hydrostatic one
------------------------------------------------------------------------- */

void PairSPHGrid::diffusion_state()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost, dim = domain->dimension;
  stage = COMM_RHO;
  comm->forward_comm(this, 1);
  columns.volume_columns(nall, fix->rho(), true, terms & ONE_MASS, model);
  double *const *G = &columns.col[Columns::CGX];
  if (diffusion.renormalised()) {
    diffusion.sums.grow(nall);
    density_gradient();
    if (force->newton_pair) {
      stage = COMM_GRADSUM;
      comm->reverse_comm(this, Diffusion::nsums(dim));
    }
    diffusion.finish_gradient(nlocal, nall, dim, walls.groupbit(), G, (terms & ONE_MASS) ? one_mass : 1.0);
    stage = COMM_GRADIENT;
    comm->forward_comm(this, dim);
  } else if (diffusion.kind() == Diffusion::FOURTAKAS)
    diffusion.hydrostatic_gradient(nall, dim, model, set.walls.accel, walls.groupbit(), fix->rho(), G);
}

/* ----------------------------------------------------------------------
   particle shifting (sphgrid_shifting.h): its sums at x^n with the volumes
   of rho^{n+1}, the owners' shares of the ghosts', the shifting velocity
   that fix sphgrid adds to the next drift
------------------------------------------------------------------------- */

void PairSPHGrid::shift(bool given)
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost, dim = domain->dimension;
  shifting.sums.grow(nall);
  columns.volume_columns(nall, fix->rho(), true, false, model, walls.groupbit());
  shifting_sums();
  if (force->newton_pair) {
    stage = COMM_SHIFTSUM;
    comm->reverse_comm(this, Shifting::nsums(dim));
  }
  // the free-surface particles and, where there are any, those within their support
  // (none with surface no: the whole shift everywhere, capped)
  // (with given, u_s is the transport velocity's: no surface test)
  int here = !given && shifting.surface_test()
      ? shifting.classify(nlocal, dim, fix->groupbit, walls.groupbit(), columns.col[Columns::CSURFACE])
      : 0;
  int any = 0;
  if (!given) MPI_Allreduce(&here, &any, 1, MPI_INT, MPI_SUM, world);
  if (any) {
    stage = COMM_SURFACE;
    comm->forward_comm(this, 1);
    near_surface();
    if (force->newton_pair) {
      stage = COMM_NEARSUM;
      comm->reverse_comm(this, 1);
    }
  }
  shifting.finish(nlocal, nall, dim, fix->groupbit, walls.groupbit(), fix->h(), fix->shift_velocity(), any > 0,
                  given);
}

/* ----------------------------------------------------------------------
   the transport velocity (sphgrid_transport.h): the owners' shares of the
   ghosts' sums of the force pass, then u_s = dt/2 a_b for the next drift
------------------------------------------------------------------------- */

void PairSPHGrid::transport_velocity()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost, dim = domain->dimension;
  if (force->newton_pair) {
    stage = COMM_TRANSPORTSUM;
    comm->reverse_comm(this, dim);
  }
  transport.finish(model, nlocal, nall, dim, fix->groupbit, walls.groupbit(), update->dt, fix->shift_velocity(),
                   Shifting::NSTATE);
}

/* ----------------------------------------------------------------------
   per-particle quantities of the pair loop, for owned and ghost particles;
   with track, the drift since the last prune
------------------------------------------------------------------------- */

void PairSPHGrid::prepare_particles(int n, bool track, bool fresh)
{
  const double *h = fix->h();
  // (with walls also the viscous velocity: v, until wall_state() sets the
  // no-slip wall particles')
  const double drift = columns.fill_motion(n, h, track ? windows.reference() : nullptr,
                                           windows.reference_len(), !model.uniform_h(),
                                           model.kernel.support(), walls.on());
  if (track) windows.set_drift(drift);
  // the mass, viscosity and h of an atom index change only where the atoms
  // were exchanged or sorted, i.e. at a list build, unless masses are per
  // atom or h varies
  if (fresh || atom->rmass || !model.uniform_h()) columns.fill_constants(n, h, model);
  // the wall flags change where the masks do: at a list build
  if (walls.on() && fresh) columns.fill_wall_flags(n, walls.groupbit());
  // a window's lanes past the last particle read zeros
  columns.pad(n);
}

/* ----------------------------------------------------------------------
   Adami wall state (sphgrid_walls.h): the sums over each wall particle's
   fluid neighbours, the owners' shares of the ghosts', the state, the
   ghosts' state, the wall particles' columns
------------------------------------------------------------------------- */

void PairSPHGrid::wall_state()
{
  if (update->setupflag) check_wall_thickness();
  double *rho = fix->rho(), *p = fix->pressure();
  walls.sums(model, rho, p, fix->h());
  if (force->newton_pair) {
    stage = COMM_WALLSTEPSUM;
    comm->reverse_comm(this, Walls::NSUM);
  }
  walls.state(model, rho, p);
  stage = COMM_WALLSTATE;
  comm->forward_comm(this, Walls::NSTATE);
  walls.columns(columns, model, rho, p, set.artificial(), terms & ONE_MASS);
}

/* ----------------------------------------------------------------------
   at the set-up of a run: an ERROR where a wall is thinner than the fluid
   particles' support (Walls::moments() ... thickness_verdict()); it only
   borrows the wall sums' columns, which wall_state() then fills afresh
------------------------------------------------------------------------- */

void PairSPHGrid::check_wall_thickness()
{
  const double *h = fix->h();
  walls.moments(model, h);
  if (force->newton_pair) {
    stage = COMM_WALLSUM;
    comm->reverse_comm(this, Walls::NSUM);
  }
  walls.directions(model);
  stage = COMM_WALLDIRECTION;
  comm->forward_comm(this, Walls::NDIRECTION);
  walls.depths(model, h);
  if (force->newton_pair) {
    stage = COMM_WALLDEPTH;
    comm->reverse_comm(this, Walls::NDEPTH);
  }
  walls.thickness_verdict(model);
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
    if (atom->mass[t] != atom->mass[1] || model.material[t].mu != model.material[1].mu) return false;
  one_mass = atom->mass[1];
  one_mu = model.material[1].mu;
  return one_mass > 0.0;
}

/* ---------------------------------------------------------------------- */

int PairSPHGrid::pack_forward_comm(int n, int *list, double *buf, int, int *)
{
  const double *rho = fix->rho();
  int m = 0;
  if (stage == COMM_RHO) {
    for (int k = 0; k < n; k++) buf[m++] = rho[list[k]];
  } else if (stage == COMM_WALLSTATE) {
    m = walls.pack_state(n, list, rho, fix->pressure(), buf);
  } else if (stage == COMM_WALLDIRECTION) {
    m = walls.pack_direction(n, list, buf);
  } else if (stage == COMM_GRADIENT) {
    const int dim = domain->dimension;
    for (int k = 0; k < n; k++)
      for (int c = 0; c < dim; c++) buf[m++] = columns.col[Columns::CGX + c][list[k]];
  } else if (stage == COMM_SURFACE) {
    for (int k = 0; k < n; k++) buf[m++] = columns.col[Columns::CSURFACE][list[k]];
  }
  return m;
}

void PairSPHGrid::unpack_forward_comm(int n, int first, double *buf)
{
  double *rho = fix->rho();
  if (stage == COMM_RHO) {
    for (int i = first, m = 0; i < first + n; i++) rho[i] = buf[m++];
  } else if (stage == COMM_WALLSTATE) {
    walls.unpack_state(first, n, rho, fix->pressure(), buf);
  } else if (stage == COMM_WALLDIRECTION) {
    walls.unpack_direction(first, n, buf);
  } else if (stage == COMM_GRADIENT) {
    const int dim = domain->dimension;
    for (int i = first, m = 0; i < first + n; i++)
      for (int c = 0; c < dim; c++) columns.col[Columns::CGX + c][i] = buf[m++];
  } else if (stage == COMM_SURFACE) {
    for (int i = first, m = 0; i < first + n; i++) columns.col[Columns::CSURFACE][i] = buf[m++];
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
  } else if (stage == COMM_WALLSUM || stage == COMM_WALLSTEPSUM) {
    m = walls.pack_sums(first, n, buf, stage == COMM_WALLSTEPSUM);
  } else if (stage == COMM_WALLDEPTH) {
    m = walls.pack_depth(first, n, buf);
  } else if (stage == COMM_GRADSUM) {
    m = diffusion.sums.pack(first, n, Diffusion::nsums(domain->dimension), buf);
  } else if (stage == COMM_SHIFTSUM) {
    m = shifting.sums.pack(first, n, Shifting::nsums(domain->dimension), buf);
  } else if (stage == COMM_NEARSUM) {
    const double *near = shifting.sums.col()[Shifting::near_column(domain->dimension)];
    for (int i = first; i < first + n; i++) buf[m++] = near[i];
  } else if (stage == COMM_TRANSPORTSUM) {
    m = transport.sums.pack(first, n, domain->dimension, buf);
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
  } else if (stage == COMM_WALLSUM || stage == COMM_WALLSTEPSUM) {
    walls.unpack_sums(n, list, buf, stage == COMM_WALLSTEPSUM);
  } else if (stage == COMM_WALLDEPTH) {
    walls.unpack_depth(n, list, buf);
  } else if (stage == COMM_GRADSUM) {
    diffusion.sums.unpack(n, list, Diffusion::nsums(domain->dimension), buf);
  } else if (stage == COMM_SHIFTSUM) {
    shifting.sums.unpack(n, list, Shifting::nsums(domain->dimension), buf);
  } else if (stage == COMM_NEARSUM) {
    double *near = shifting.sums.col()[Shifting::near_column(domain->dimension)];
    for (int k = 0; k < n; k++) near[list[k]] += buf[m++];
  } else if (stage == COMM_TRANSPORTSUM) {
    transport.sums.unpack(n, list, domain->dimension, buf);
  }
}

/* ----------------------------------------------------------------------
   hmax: the largest h the lists were sized for (a double);
   sphgrid/model (MODEL_EXTRACT): the Model, for fix sphgrid and compute
   sphgrid/atom
------------------------------------------------------------------------- */

void *PairSPHGrid::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "hmax") == 0) return (void *) &model.h_max;
  if (strcmp(str, MODEL_EXTRACT) == 0) return (void *) &model;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

void PairSPHGrid::finish()
{
  windows.finish();
}

/* ---------------------------------------------------------------------- */

double PairSPHGrid::memory_usage()
{
  return Pair::memory_usage() + columns.memory_usage() + windows.memory_usage() + walls.memory_usage() +
      diffusion.sums.memory_usage() + shifting.sums.memory_usage() + transport.sums.memory_usage();
}
