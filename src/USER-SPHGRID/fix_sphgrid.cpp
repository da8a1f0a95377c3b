/* ----------------------------------------------------------------------
   USER-SPHGRID: fix sphgrid

   Owns the SPH state in stock per-atom storage (two fix property/atom
   instances it creates, or reuses when the deck defined them first):
     d_h     smoothing length, with ghosts (border communication)
     d_rho   density; d_drho its rate; d_p pressure (no border communication:
             pair sphgrid sends d_rho to ghosts every step itself)
   and advances the group by kick-drift-kick (velocity Verlet; Monaghan,
   Rep. Prog. Phys. 68 (2005) 1703, sec. 9), the density advanced with the
   positions by a whole step (the leapfrog of v and rho):
     v(t+dt/2) = v(t) + dt/2 a(t)
     x(t+dt)   = x(t) + dt v(t+dt/2)
     rho(t+dt) = rho(t) + dt drho/dt(x(t+dt/2), v(t+dt/2))   (advance_density(),
                 called by pair sphgrid between its continuity and force passes)
     v(t+dt)   = v(t+dt/2) + dt/2 a(t+dt)
   The density update uses dt itself, not dtf (which carries ftm2v): it is
   right in every units style. The fix reads the model (kernel, materials,
   h limits, wall group) from pair sphgrid through Pair::extract
   (sphgrid_model.h), not the pair's class.

   Time-step limits (Morris, Fox & Zhu, J. Comput. Phys. 136 (1997) 214,
   eq. 25-27; Monaghan 1992):
     dt <= cfl h / (c + |v|),  viscous h^2 / nu,  force sqrt(h / |a|)
   with coefficients 0.25, 0.125, 0.25 by default.
------------------------------------------------------------------------- */

#include "fix_sphgrid.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_property_atom.h"
#include "force.h"
#include "integrate.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "pair.h"
#include "sphgrid_checks.h"
#include "sphgrid_model.h"
#include "sphgrid_shifting.h"
#include "sphgrid_terms.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;
using namespace SPHGrid;

static constexpr double BIG = 1.0e300;

/* ---------------------------------------------------------------------- */

FixSPHGrid::FixSPHGrid(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), id_h(nullptr), id_state(nullptr), model(nullptr), shifting(false),
    shift_cap(0.0), vshift(nullptr), nmax_shift(0)
{
  time_integrate = 1;
  vector_flag = 1;
  size_vector = 4;
  extvector = 0;
  global_freq = 1;
  dynamic_group_allow = 0;

  h_default = 0.0;
  adaptive = 0;
  c_cfl = 0.25;
  c_viscous = 0.125;
  c_force = 0.25;
  safety = 1.0;
  dtmax = BIG;
  dtmin = 0.0;
  density_limit = 0.5;
  check_every = 1;
  last = {BIG, BIG, BIG};
  laststep = -1;
  first_step_checked = false;
  density_step = -1;
  checked_step = -1;
  index_rho = index_drho = index_p = index_h = -1;

  auto positive = [&](int iarg, const char *kw) {
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, std::string("fix sphgrid ") + kw, error);
    const double value = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    if (!(value > 0.0))
      error->all(FLERR, "fix sphgrid {} {}: the value must be > 0", kw, arg[iarg + 1]);
    return value;
  };

  int iarg = 3;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    if (kw == "h") {
      h_default = positive(iarg, "h");
      iarg += 2;
    } else if (kw == "adaptive") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix sphgrid adaptive", error);
      adaptive = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (kw == "cfl") {
      c_cfl = positive(iarg, "cfl");
      iarg += 2;
    } else if (kw == "viscous") {
      c_viscous = positive(iarg, "viscous");
      iarg += 2;
    } else if (kw == "force") {
      c_force = positive(iarg, "force");
      iarg += 2;
    } else if (kw == "safety") {
      safety = positive(iarg, "safety");
      if (safety > 1.0)
        error->all(FLERR, "fix sphgrid safety {}: the safety factor must be in (0, 1]", safety);
      iarg += 2;
    } else if (kw == "dtmax") {
      dtmax = positive(iarg, "dtmax");
      iarg += 2;
    } else if (kw == "dtmin") {
      dtmin = positive(iarg, "dtmin");
      iarg += 2;
    } else if (kw == "densitylimit") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix sphgrid densitylimit", error);
      density_limit = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (!(density_limit > 0.0))
        error->all(FLERR, "fix sphgrid densitylimit {}: the largest allowed |rho/rho0 - 1| must "
                   "be > 0", arg[iarg + 1]);
      iarg += 2;
    } else if (kw == "check") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix sphgrid check", error);
      check_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (check_every < 0)
        error->all(FLERR, "fix sphgrid check {}: use a step interval >= 1, or 0 for no checks",
                   check_every);
      iarg += 2;
    } else
      error->all(FLERR,
                 "Unknown fix sphgrid keyword '{}': use h, adaptive, cfl, viscous, force, safety, "
                 "dtmax, dtmin, densitylimit or check",
                 kw);
  }
  if (dtmin > dtmax)
    error->all(FLERR, "fix sphgrid dtmin {} is larger than dtmax {}", dtmin, dtmax);
}

/* ---------------------------------------------------------------------- */

FixSPHGrid::~FixSPHGrid()
{
  // The property/atom fixes stay: the state survives unfix or a re-defined
  // fix sphgrid (which then finds and reuses it); clear removes them with the rest.
  delete[] id_h;
  delete[] id_state;
  memory->destroy(vshift);
}

/* ----------------------------------------------------------------------
   create the per-atom state, or reuse what the deck defined already
   (for example to read it from a data file before this fix exists)
------------------------------------------------------------------------- */

void FixSPHGrid::post_constructor()
{
  int flag, cols;
  if (atom->find_custom("h", flag, cols) < 0) {
    id_h = utils::strdup(std::string(id) + "_SPHGRID_H");
    modify->add_fix(fmt::format("{} all property/atom d_h ghost yes", id_h));
  }
  const char *names[3] = {"rho", "drho", "p"};
  std::string missing;
  for (auto name : names)
    if (atom->find_custom(name, flag, cols) < 0) missing += std::string(" d_") + name;
  if (!missing.empty()) {
    id_state = utils::strdup(std::string(id) + "_SPHGRID_STATE");
    modify->add_fix(fmt::format("{} all property/atom{}", id_state, missing));
  }
  find_state();
}

void FixSPHGrid::find_state()
{
  int flag, cols, ghost;
  index_h = atom->find_custom_ghost("h", flag, cols, ghost);
  if (index_h < 0 || flag != 1 || cols != 0 || !ghost)
    error->all(FLERR, "fix sphgrid: per-atom property d_h must be a double vector with ghost yes "
                      "(fix property/atom d_h ghost yes), or left to fix sphgrid to create");
  const char *names[3] = {"rho", "drho", "p"};
  int *index[3] = {&index_rho, &index_drho, &index_p};
  for (int k = 0; k < 3; k++) {
    *index[k] = atom->find_custom(names[k], flag, cols);
    if (*index[k] < 0 || flag != 1 || cols != 0)
      error->all(FLERR, "fix sphgrid: per-atom property d_{} must be a double vector (fix "
                 "property/atom d_{}), or left to fix sphgrid to create", names[k], names[k]);
  }
}

double *FixSPHGrid::rho() const { return atom->dvector[index_rho]; }
double *FixSPHGrid::drho() const { return atom->dvector[index_drho]; }
double *FixSPHGrid::pressure() const { return atom->dvector[index_p]; }
double *FixSPHGrid::h() const { return atom->dvector[index_h]; }

double *FixSPHGrid::shift_velocity()
{
  if (atom->nmax > nmax_shift) {
    nmax_shift = atom->nmax;
    memory->destroy(vshift);
    memory->create(vshift, SPHGrid::Shifting::NSTATE * nmax_shift, "sphgrid:vshift");
  }
  return vshift;
}

/* ---------------------------------------------------------------------- */

int FixSPHGrid::setmask()
{
  int mask = 0;
  mask |= INITIAL_INTEGRATE;
  mask |= FINAL_INTEGRATE;
  mask |= END_OF_STEP;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixSPHGrid::init()
{
  find_state();
  Pair *pair = force->pair_match("sphgrid", 1, 0);
  int dim = 0;
  model = pair ? (const Model *) pair->extract(MODEL_EXTRACT, dim) : nullptr;
  if (!model)
    error->all(FLERR, "fix sphgrid needs pair_style sphgrid, which computes the SPH forces and "
                      "density rate");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "fix sphgrid does not support run_style respa: use run_style verlet");
  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;
}

/* ----------------------------------------------------------------------
   give h and rho to the atoms that have none, before pair sphgrid sizes
   its cut-off from h_max
------------------------------------------------------------------------- */

void FixSPHGrid::init_state(const Model &m)
{
  find_state();
  double *hh = h(), *r = rho();
  const int *type = atom->type;
  bigint unset = 0, bad_h = 0, bad_rho = 0, far_rho = 0, nlocal_unset = 0;
  tagint first_bad = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (hh[i] == 0.0) {
      if (h_default > 0.0) hh[i] = h_default;
      else nlocal_unset++;
    }
    // h^-(d+2) scales the kernel gradient: it must be a finite number too
    if (!(hh[i] >= 0.0) || (hh[i] > 0.0 && !std::isfinite(1.0 / std::pow(hh[i], domain->dimension + 2)))) {
      bad_h++;
      if (!first_bad) first_bad = atom->tag[i];
    }
    if (r[i] == 0.0) r[i] = m.material[type[i]].rho0;
    if (!(r[i] > 0.0)) bad_rho++;
    // a continuity start already beyond densitylimit would throw particles out of
    // the box in the first drift, before the first check (summation computes rho)
    else if (m.continuity() && check_every && fabs(r[i] / m.material[type[i]].rho0 - 1.0) > density_limit)
      far_rho++;
    if (!m.continuity()) drho()[i] = 0.0;    // not used by summation density
  }
  bigint all[4], local[4] = {nlocal_unset, bad_h, bad_rho, far_rho};
  MPI_Allreduce(local, all, 4, MPI_LMP_BIGINT, MPI_SUM, world);
  unset = all[0];
  if (unset)
    error->all(FLERR, "fix sphgrid: {} particles have no smoothing length: give the fix the h "
               "keyword or set d_h (set group all d_h VALUE)", unset);
  if (all[1]) {
    tagint t = 0;
    MPI_Allreduce(&first_bad, &t, 1, MPI_LMP_TAGINT, MPI_MAX, world);
    error->all(FLERR, "fix sphgrid: {} particles have a smoothing length h <= 0 or not a number "
               "(atom {} among them), or so small that h^-(d+2) overflows: h must be > 0", all[1], t);
  }
  if (all[2])
    error->all(FLERR, "fix sphgrid: {} particles have a density <= 0 or not a number: set d_rho "
               "> 0 or leave it 0 to start from rho0", all[2]);
  if (all[3])
    error->all(FLERR, "fix sphgrid: {} particles start with a density more than {} away from rho0 "
               "(relative, densitylimit): set d_rho near rho0 (or 0 for rho0), or raise densitylimit",
               all[3], density_limit);
}

/* ---------------------------------------------------------------------- */

void FixSPHGrid::setup(int)
{
  last = limits();
  if (adaptive) set_timestep(last.min());
  else warn_if_above_limits("at set-up");
  first_step_checked = false;
}

/* ----------------------------------------------------------------------
   a fixed time step above a limit gets a warning that names the limit; it
   is checked at set-up and once more after the first step, when the forces
   of fixes defined after this one (fix gravity, fix addforce) are included
------------------------------------------------------------------------- */

void FixSPHGrid::warn_if_above_limits(const char *when)
{
  const double limit = last.min();
  if (update->dt > limit && comm->me == 0)
    error->warning(FLERR,
                   "fix sphgrid: time step {:.6g} exceeds the {} limit {:.6g} of Morris et al. "
                   "1997 {} (cfl {:.6g}, viscous {:.6g}, force {:.6g}): lower the timestep or use "
                   "fix sphgrid adaptive yes",
                   update->dt, last.which(), limit, when, last.cfl, last.viscous, last.force);
}

/* ---------------------------------------------------------------------- */

void FixSPHGrid::initial_integrate(int)
{
  half_step(true, false);
  density_step = update->ntimestep;
}

/* ----------------------------------------------------------------------
   rho^{n+1} = rho^n + dt drho/dt, with the rate pair sphgrid just computed
   at x^{n+1/2} from v^{n+1/2}: called by the pair between its continuity
   pass and its forces, once per step (not at set-up, when no step is taken).
   With the kicks of v this is the leapfrog of (v, rho): a sound wave keeps
   its amplitude for omega dt < 2 (Hairer, Lubich & Wanner 2003, Acta Numer.
   12, 399), where kicking rho with the rate of the last force pass is the
   forward Euler step for it and grows every mode at any dt.
------------------------------------------------------------------------- */

void FixSPHGrid::advance_density()
{
  if (update->setupflag || density_step != update->ntimestep) return;
  density_step = -1;
  double *r = rho();
  const double *dr = drho();
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) r[i] += dtv * dr[i];
}

void FixSPHGrid::final_integrate()
{
  // the state check of this step runs in the same pass as the last kick
  // (end_of_step() comes after it; no style moves the atoms in between)
  const bool check = check_due();
  const int bad = half_step(false, check);
  if (check) {
    report_state(bad);
    checked_step = update->ntimestep;
  }
}

bool FixSPHGrid::check_due() const
{
  return check_every && update->ntimestep % check_every == 0;
}

/* ----------------------------------------------------------------------
   half a kick of v, then with drift the drift of x by a whole step
   (rho: advance_density), with shifting by dt (v + u_s), v corrected by
   dt (u_s . grad) v and rho by dt u_s . grad rho; with check, the state checks of every atom in
   the same pass, their bits or-ed (0: every check passed). In 2d only x and
   y move and v_z is kept 0, so that fix enforce2d is not needed.
------------------------------------------------------------------------- */

int FixSPHGrid::half_step(bool drift, bool check)
{
  if (atom->nlocal == 0) return 0;
  std::vector<double> tables;
  const StateCheck c = check ? state_check(tables) : StateCheck{};
  // (a drift step checks nothing: the checks come with the last kick)
  const bool shift = drift && shifting && vshift;
  // one mass per type for all types (and, with the checks, one h_max and rho0):
  // the loop reads numbers, not a per-type table per atom (a gather)
  bool one = !atom->rmass && (!check || c.one_table);
  for (int t = 2; t <= atom->ntypes && one; t++) one = atom->mass[t] == atom->mass[1];
  // (the wall colour check where there are walls)
  const bool walls = check && c.walls();
  const int bits = (domain->dimension == 3) | (drift ? 2 : 0) | (check && !drift ? 4 : 0) | (atom->rmass ? 8 : 0) |
      (shift ? 16 : 0) | (one ? 32 : 0) | (walls && !drift ? 64 : 0);
  int bad = 0;
  dispatch_bits<128>(bits, [&](auto b) {
    constexpr int B = decltype(b)::value;
    bad = half_step<(B & 1) ? 3 : 2, (B & 2) != 0, (B & 4) != 0, (B & 8) != 0, (B & 18) == 18, (B & 40) == 32,
                    (B & 68) == 68>(c);
  });
  return bad;
}

StateCheck FixSPHGrid::state_check(std::vector<double> &tables) const
{
  return StateCheck(atom, rho(), h(), groupbit, density_limit, *model, tables);
}

// (failed by value: see StateCheck)
template <int DIM, bool DRIFT, bool CHECK, bool RMASS, bool SHIFT, bool ONE, bool WALLS>
int FixSPHGrid::half_step(const StateCheck failed)
{
  double *const x = &atom->x[0][0], *const v = &atom->v[0][0];
  const double *const us = vshift;
  constexpr int NS = SPHGrid::Shifting::NSTATE;
  double *const rho_ = rho();
  const double *const f = &atom->f[0][0];
  const double *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int everyone = igroup == 0;    // group all (group 0): every atom moves
  const int gbit = groupbit;
  // per type dt/2 / m (no division per particle unless masses are per atom)
  std::vector<double> dtfm_type(atom->ntypes + 1, 0.0);
  if (!RMASS)
    for (int t = 1; t <= atom->ntypes; t++) dtfm_type[t] = dtf / mass[t];
  const double *const dtfm_t = dtfm_type.data();
  const double dtfm_one = ONE ? dtfm_t[1] : 0.0;
  const double dt = dtv, dtf_ = dtf;
  // the cap of a shift (pair_style sphgrid shifting ... max F): with none, BIG
  const double cap = shift_cap > 0.0 ? shift_cap : BIG, cap2 = cap * cap;

  int bad = 0;
#pragma omp simd reduction(| : bad)
  for (int i = 0; i < nlocal; i++) {
    // an atom outside the group gets no kick and no drift (branch-free)
    const bool in = everyone | ((mask[i] & gbit) != 0);
    const double dtfm_i = RMASS ? dtf_ / rmass[i] : (ONE ? dtfm_one : dtfm_t[type[i]]);
    const double dtfm = in ? dtfm_i : 0.0;
    const double dtx = in ? dt : 0.0;
    // the shift of this drift, dt s u_s with s < 1 where |dt u_s| exceeds the
    // cap (its corrections scaled with it: they are linear in u_s; s = 1
    // exactly below the cap)
    double sc = 1.0;
    if (SHIFT) {
      double u2 = 0.0;
      for (int k = 0; k < DIM; k++) u2 += us[NS * i + k] * us[NS * i + k];
      const double d2 = dtx * dtx * u2;
      sc = d2 > cap2 ? cap / sqrt(d2) : 1.0;
    }
    for (int k = 0; k < DIM; k++) {
      // with the shift, the velocity of the flow at the particle's new place
      // (Taylor series: v += dt (u_s . grad) v)
      const double vk = v[3 * i + k] + dtfm * f[3 * i + k] + (SHIFT ? dtx * (sc * us[NS * i + 3 + k]) : 0.0);
      v[3 * i + k] = vk;
      if (DRIFT) x[3 * i + k] += dtx * (SHIFT ? vk + sc * us[NS * i + k] : vk);
    }
    // and the density of the flow at the new place (rho += dt u_s . grad rho)
    if (SHIFT) rho_[i] += dtx * (sc * us[NS * i + 6]);
    if (DIM == 2) v[3 * i + 2] = in ? 0.0 : v[3 * i + 2];
    if (CHECK) bad |= failed.check<ONE, WALLS>(i);
  }
  return bad;
}

/* ---------------------------------------------------------------------- */

void FixSPHGrid::end_of_step()
{
  // (a step whose final kick ran checked the state there)
  if (check_due() && checked_step != update->ntimestep) check_state();
  if (adaptive) {
    last = limits();
    set_timestep(last.min());
  } else if (!first_step_checked) {
    const double before = last.min();
    last = limits();
    if (last.min() < before && update->dt <= before) warn_if_above_limits("after the first step");
  }
  first_step_checked = true;
}

/* ----------------------------------------------------------------------
   stop a run whose state is no longer physical, with what went wrong
------------------------------------------------------------------------- */

void FixSPHGrid::check_state()
{
  int bad = 0;
  if (atom->nlocal) {
    std::vector<double> tables;
    const StateCheck failed = state_check(tables);
    for (int i = 0; i < atom->nlocal; i++) bad |= failed(i);
  }
  report_state(bad);
}

// bad: the or of the check bits of this rank's atoms (half_step(), check_state())
void FixSPHGrid::report_state(int bad)
{
  using SC = StateCheck;
  int local[SC::NCHECK] = {0, 0, 0, 0};
  tagint who[SC::NCHECK] = {0, 0, 0, 0};
  // the common case is bad == 0; else a second pass finds which, and for which atom
  if (bad) {
    std::vector<double> tables;
    state_check(tables).find(atom->nlocal, atom->tag, local, who);
  }
  int any[SC::NCHECK];
  MPI_Allreduce(local, any, SC::NCHECK, MPI_INT, MPI_MAX, world);
  if (!(any[SC::NONFINITE] || any[SC::DENSITY] || any[SC::HGROWN] || any[SC::INWALL])) return;

  tagint first[SC::NCHECK];
  MPI_Allreduce(who, first, SC::NCHECK, MPI_LMP_TAGINT, MPI_MAX, world);
  const double hmax = model->h_max;
  const auto &lim = limits();
  if (any[SC::HGROWN])
    error->all(FLERR,
               "fix sphgrid: at step {} the smoothing length of atom {} changed during the run (it "
               "is above the largest h of its type that the neighbor lists were sized for (h_max {} overall), not > 0, "
               "or no longer the h all particles shared): pairs would be missed or wrong; change d_h "
               "between runs, not during one",
               update->ntimestep, first[SC::HGROWN], hmax);
  if (any[SC::INWALL])
    error->all(FLERR,
               "fix sphgrid: at step {} atom {} is inside the wall (its kernel is more than {:.0f} % "
               "wall particles): it went through the wall. Time step {:.6g}; limits cfl {:.6g}, "
               "viscous {:.6g}, force {:.6g} (Morris et al. 1997): lower the timestep or use adaptive "
               "yes, raise c0, or make the wall thicker than the support",
               update->ntimestep, first[SC::INWALL], 100.0 * Model::WALL_INSIDE, update->dt, lim.cfl,
               lim.viscous, lim.force);
  if (any[SC::NONFINITE])
    error->all(FLERR,
               "fix sphgrid: at step {} atom {} has a position, velocity or density that is not a "
               "finite number: the run is unstable. Time step {:.6g}; limits cfl {:.6g}, viscous "
               "{:.6g}, force {:.6g} (Morris et al. 1997): lower the timestep or use adaptive yes",
               update->ntimestep, first[SC::NONFINITE], update->dt, lim.cfl, lim.viscous, lim.force);
  error->all(FLERR,
             "fix sphgrid: at step {} the density of atom {} is more than {} away from rho0 "
             "(relative): the flow is no longer weakly compressible or the run is unstable. Raise "
             "c0 (Mach number), lower the timestep (now {:.6g}; limits cfl {:.6g}, viscous {:.6g}, "
             "force {:.6g}) or change densitylimit",
             update->ntimestep, first[SC::DENSITY], density_limit, update->dt, lim.cfl, lim.viscous,
             lim.force);
}

/* ----------------------------------------------------------------------
   the three limits over the integrated group, all ranks
------------------------------------------------------------------------- */

FixSPHGrid::Limits FixSPHGrid::limits()
{
  double **v = atom->v, **f = atom->f;
  const double *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type, *mask = atom->mask;
  const double *r = rho(), *hh = h();
  const int nlocal = atom->nlocal;
  const double ftm2v = force->ftm2v;

  double lim[3] = {BIG, BIG, BIG};
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const Material &m = model->material[type[i]];
    const double hi = hh[i];
    const double vmag = sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    const double rhoi = r[i] > 0.0 ? r[i] : m.rho0;    // a broken state still gets limits
    const double c = m.sound_speed(rhoi);
    // fmin: a limit that is not a number (a broken state) does not hide the others
    lim[0] = fmin(lim[0], c_cfl * hi / (c + vmag));
    if (m.mu > 0.0) lim[1] = fmin(lim[1], c_viscous * hi * hi * rhoi / m.mu);
    const double fmag = sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + f[i][2] * f[i][2]);
    const double amag = fmag * ftm2v / (rmass ? rmass[i] : mass[type[i]]);
    if (amag > 0.0) lim[2] = fmin(lim[2], c_force * sqrt(hi / amag));
  }
  double all[3];
  MPI_Allreduce(lim, all, 3, MPI_DOUBLE, MPI_MIN, world);
  return {safety * all[0], safety * all[1], safety * all[2]};
}

double FixSPHGrid::Limits::min() const { return MIN(cfl, MIN(viscous, force)); }

const char *FixSPHGrid::Limits::which() const
{
  if (cfl <= viscous && cfl <= force) return "CFL";
  if (viscous <= force) return "viscous";
  return "force";
}

/* ----------------------------------------------------------------------
   reset the time step the way fix dt/reset does
------------------------------------------------------------------------- */

void FixSPHGrid::set_timestep(double dt)
{
  if (!(dt < BIG)) return;    // nothing limits the step (no moving, viscous or forced atom)
  dt = MIN(dt, dtmax);
  if (!(dt > 0.0) || dt < dtmin)
    error->all(FLERR, "fix sphgrid: the adaptive time step {:.6g} fell below dtmin {:.6g} at step "
               "{} ({} limit)", dt, dtmin, update->ntimestep, last.which());
  // a step so far below the CFL limit that LAMMPS's largest step count would
  // not advance the flow by one CFL step: a limit out of all physical range
  // (an absurd viscosity or force), not a run to wait for
  if (last.cfl < BIG && dt * (double) MAXBIGINT < last.cfl)
    error->all(FLERR, "fix sphgrid: the adaptive time step {:.6g} ({} limit) is {:.3g} times the "
               "CFL limit {:.6g}: no run of LAMMPS's largest step count would reach one CFL step; "
               "check the viscosity (pair_coeff mu), the forces and h", dt, last.which(),
               dt / last.cfl, last.cfl);
  if (dt == update->dt) return;
  laststep = update->ntimestep;
  update->update_time();
  update->dt = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

void FixSPHGrid::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;
}

/* ----------------------------------------------------------------------
   global vector: the CFL, viscous and force limits of the last check, and
   the time step now
------------------------------------------------------------------------- */

double FixSPHGrid::compute_vector(int n)
{
  switch (n) {
    case 0: return last.cfl;
    case 1: return last.viscous;
    case 2: return last.force;
    default: return update->dt;
  }
}
