/* ----------------------------------------------------------------------
   USER-SPHGRID: fix sphgrid/move

   Moves the atoms of its group along a prescribed path and sets their
   velocity to the path's, for walls of pair sphgrid (Adami, Hu & Adams
   2012 read the wall velocity for the no-slip condition, eq. 22-23).
   Unlike fix move, which counts steps (x = x0 + V (n - n0) dt) and so stops
   a run whose time step changes, every style here is written in the
   simulated time t = atime + (n - atimestep) dt that LAMMPS keeps across a
   change of dt (Update::update_time(), which fix sphgrid calls before it
   resets dt), so a path is exact whatever sequence of steps reaches t:
     linear  x = x0 + V (t - t0),                   v = V
     wiggle  x = x0 + A sin(w (t - t0)),            v = A w cos(w (t - t0))
     rotate  x = P + R(w (t - t0)) (x0 - P),        v = w a x (x - P)
             (R: the rotation about the unit axis a by Rodrigues' formula)
   variable: v from equal-style variables of time, x advanced by the
     trapezoidal rule x += dt (v^n + v^{n+1}) / 2 (exact for a velocity
     linear in time, else second order in dt).
   x0 is the unwrapped position at t0 (the fix's creation), kept per atom
   through migration and restart files.
------------------------------------------------------------------------- */

#include "fix_sphgrid_move.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "update.h"
#include "variable.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double TWO_PI = 6.28318530717958647692;

/* ---------------------------------------------------------------------- */

FixSPHGridMove::FixSPHGridMove(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), style(LINEAR), omega(0.0), vvar{-1, -1, -1}, t0(0.0), x0(nullptr)
{
  time_integrate = 1;
  restart_global = 1;
  restart_peratom = 1;
  peratom_flag = 1;
  size_peratom_cols = 3;
  peratom_freq = 1;
  for (int k = 0; k < 3; k++) vel[k] = point[k] = axis[k] = 0.0;

  const char *usage = "use fix ID group sphgrid/move linear Vx Vy Vz, wiggle Ax Ay Az period, rotate "
                      "Px Py Pz Ax Ay Az period, or variable v_vx v_vy v_vz (NULL for 0)";
  if (narg < 4) error->all(FLERR, "Illegal fix sphgrid/move command: {}", usage);
  const std::string kind = arg[3];
  auto period = [&](int iarg) {
    const double T = utils::numeric(FLERR, arg[iarg], false, lmp);
    if (!(T > 0.0))
      error->all(FLERR, "fix sphgrid/move {} period {}: the period must be > 0", kind, arg[iarg]);
    return TWO_PI / T;
  };
  int nwant = 0;
  if (kind == "linear") style = LINEAR, nwant = 3;
  else if (kind == "wiggle") style = WIGGLE, nwant = 4;
  else if (kind == "rotate") style = ROTATE, nwant = 7;
  else if (kind == "variable") style = VARIABLE, nwant = 3;
  else error->all(FLERR, "Unknown fix sphgrid/move style '{}': {}", kind, usage);
  if (narg != 4 + nwant)
    error->all(FLERR, "fix sphgrid/move {} takes {} values, not {}: {}", kind, nwant, narg - 4, usage);

  const bool d2 = domain->dimension == 2;
  if (style == LINEAR || style == WIGGLE) {
    for (int k = 0; k < 3; k++) vel[k] = utils::numeric(FLERR, arg[4 + k], false, lmp);
    if (style == WIGGLE) omega = period(7);
    if (d2 && vel[2] != 0.0)
      error->all(FLERR, "fix sphgrid/move {}: the z component {} must be 0 in a 2d simulation", kind,
                 vel[2]);
  } else if (style == ROTATE) {
    for (int k = 0; k < 3; k++) point[k] = utils::numeric(FLERR, arg[4 + k], false, lmp);
    for (int k = 0; k < 3; k++) axis[k] = utils::numeric(FLERR, arg[7 + k], false, lmp);
    omega = period(10);
    const double len = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    if (!(len > 0.0) || !std::isfinite(len))
      error->all(FLERR, "fix sphgrid/move rotate: the axis ({} {} {}) must be a nonzero vector", axis[0],
                 axis[1], axis[2]);
    for (double &a : axis) a /= len;
    if (d2 && (axis[0] != 0.0 || axis[1] != 0.0))
      error->all(FLERR, "fix sphgrid/move rotate: in a 2d simulation the axis must be z (0 0 1)");
  } else {
    for (int k = 0; k < 3; k++) {
      if (strcmp(arg[4 + k], "NULL") == 0) continue;
      if (strncmp(arg[4 + k], "v_", 2) != 0)
        error->all(FLERR, "fix sphgrid/move variable: '{}' is neither v_name nor NULL: {}", arg[4 + k],
                   usage);
      vname[k] = arg[4 + k] + 2;
    }
    if (d2 && !vname[2].empty())
      error->all(FLERR, "fix sphgrid/move variable: the z velocity must be NULL in a 2d simulation");
  }
  t0 = now();
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixSPHGridMove::~FixSPHGridMove()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(x0);
}

int FixSPHGridMove::setmask()
{
  return INITIAL_INTEGRATE;
}

// the simulated time now, kept by LAMMPS across changes of dt
double FixSPHGridMove::now() const
{
  return update->atime + (double) (update->ntimestep - update->atimestep) * update->dt;
}

/* ---------------------------------------------------------------------- */

void FixSPHGridMove::init()
{
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "fix sphgrid/move does not support run_style respa: use run_style verlet");
  for (int k = 0; k < 3; k++) {
    if (vname[k].empty()) continue;
    vvar[k] = input->variable->find(vname[k].c_str());
    if (vvar[k] < 0)
      error->all(FLERR, "fix sphgrid/move variable: variable {} does not exist: define it before the run",
                 vname[k]);
    if (!input->variable->equalstyle(vvar[k]))
      error->all(FLERR, "fix sphgrid/move variable: variable {} must be equal-style (a function of time)",
                 vname[k]);
  }
  // the group's velocity at the start, for the set-up forces and the first step
  double **v = atom->v;
  const int *mask = atom->mask;
  const double t = now();
  double vv[3] = {0.0, 0.0, 0.0}, xi[3];
  if (style == VARIABLE) variable_velocity(vv);
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (style == VARIABLE) {
      for (int k = 0; k < 3; k++) v[i][k] = vv[k];
    } else {
      motion(x0[i], t, xi, v[i]);
    }
  }
  // atoms also integrated by fix sphgrid would be moved twice
  for (auto &f : modify->get_fix_by_style("^sphgrid$")) {
    bigint both = 0, local = 0;
    for (int i = 0; i < atom->nlocal; i++) local += (mask[i] & groupbit) && (mask[i] & f->groupbit);
    MPI_Allreduce(&local, &both, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    if (both)
      error->all(FLERR, "fix sphgrid/move {}: {} of its atoms are also in the group of fix sphgrid {}, "
                 "which integrates them: give the moving wall a group of its own", id, both, f->id);
  }
}

/* ----------------------------------------------------------------------
   the path at time t (closed forms; variable has none)
------------------------------------------------------------------------- */

void FixSPHGridMove::motion(const double *x0i, double t, double *x, double *v) const
{
  const double tau = t - t0;
  if (style == LINEAR) {
    for (int k = 0; k < 3; k++) {
      x[k] = x0i[k] + vel[k] * tau;
      v[k] = vel[k];
    }
  } else if (style == WIGGLE) {
    const double s = sin(omega * tau), c = cos(omega * tau);
    for (int k = 0; k < 3; k++) {
      x[k] = x0i[k] + vel[k] * s;
      v[k] = vel[k] * omega * c;
    }
  } else {
    const double r[3] = {x0i[0] - point[0], x0i[1] - point[1], x0i[2] - point[2]};
    double d[3];
    rotate(r, omega * tau, d);
    for (int k = 0; k < 3; k++) x[k] = point[k] + d[k];
    v[0] = omega * (axis[1] * d[2] - axis[2] * d[1]);
    v[1] = omega * (axis[2] * d[0] - axis[0] * d[2]);
    v[2] = omega * (axis[0] * d[1] - axis[1] * d[0]);
  }
}

// r rotated by the angle th about the unit axis (Rodrigues' formula:
// r' = r cos + (a x r) sin + a (a . r)(1 - cos))
void FixSPHGridMove::rotate(const double *r, double th, double *out) const
{
  const double c = cos(th), s = sin(th);
  const double ar = axis[0] * r[0] + axis[1] * r[1] + axis[2] * r[2];
  const double axr[3] = {axis[1] * r[2] - axis[2] * r[1], axis[2] * r[0] - axis[0] * r[2],
                         axis[0] * r[1] - axis[1] * r[0]};
  for (int k = 0; k < 3; k++) out[k] = r[k] * c + axr[k] * s + axis[k] * ar * (1.0 - c);
}

void FixSPHGridMove::variable_velocity(double *v)
{
  modify->clearstep_compute();
  for (int k = 0; k < 3; k++) v[k] = vvar[k] >= 0 ? input->variable->compute_equal(vvar[k]) : 0.0;
  modify->addstep_compute(update->ntimestep + 1);
}

/* ----------------------------------------------------------------------
   x and v at the end of this step, t^{n+1} (ntimestep is n+1 here)
------------------------------------------------------------------------- */

void FixSPHGridMove::initial_integrate(int)
{
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double t = now();
  double vnew[3] = {0.0, 0.0, 0.0};
  if (style == VARIABLE) variable_velocity(vnew);
  const double dt = update->dt;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double xold[3] = {x[i][0], x[i][1], x[i][2]};
    if (style == VARIABLE) {
      for (int k = 0; k < domain->dimension; k++) {
        x[i][k] += 0.5 * dt * (v[i][k] + vnew[k]);
        v[i][k] = vnew[k];
      }
    } else {
      // the unwrapped position, then the image nearest the atom's old one
      motion(x0[i], t, x[i], v[i]);
      domain->remap_near(x[i], xold);
    }
  }
}

/* ----------------------------------------------------------------------
   per-atom x0: growth, copies, new atoms, migration, restart
------------------------------------------------------------------------- */

void FixSPHGridMove::grow_arrays(int nmax)
{
  memory->grow(x0, nmax, 3, "sphgrid/move:x0");
  array_atom = x0;
}

void FixSPHGridMove::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < 3; k++) x0[j][k] = x0[i][k];
}

// an atom created during the run: its path goes through where it is now
void FixSPHGridMove::set_arrays(int i)
{
  x0[i][0] = x0[i][1] = x0[i][2] = 0.0;
  if (!(atom->mask[i] & groupbit)) return;
  double xu[3];
  domain->unmap(atom->x[i], atom->image[i], xu);
  const double tau = now() - t0;
  if (style == LINEAR || style == VARIABLE) {
    for (int k = 0; k < 3; k++) x0[i][k] = xu[k] - (style == LINEAR ? vel[k] * tau : 0.0);
  } else if (style == WIGGLE) {
    for (int k = 0; k < 3; k++) x0[i][k] = xu[k] - vel[k] * sin(omega * tau);
  } else {    // the inverse rotation: the same path at -tau from here
    const double r[3] = {xu[0] - point[0], xu[1] - point[1], xu[2] - point[2]};
    double d[3];
    rotate(r, -omega * tau, d);
    for (int k = 0; k < 3; k++) x0[i][k] = point[k] + d[k];
  }
}

int FixSPHGridMove::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < 3; k++) buf[k] = x0[i][k];
  return 3;
}

int FixSPHGridMove::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < 3; k++) x0[nlocal][k] = buf[k];
  return 3;
}

int FixSPHGridMove::pack_restart(int i, double *buf)
{
  buf[0] = 4;    // the count first: other fixes skip it this way
  for (int k = 0; k < 3; k++) buf[1 + k] = x0[i][k];
  return 4;
}

void FixSPHGridMove::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < 3; k++) x0[nlocal][k] = extra[nlocal][m++];
}

void FixSPHGridMove::write_restart(FILE *fp)
{
  if (comm->me != 0) return;
  const double list[2] = {1.0, t0};
  const int size = sizeof(list);
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list, sizeof(double), 2, fp);
}

void FixSPHGridMove::restart(char *buf)
{
  const double *list = (const double *) buf;
  t0 = list[1];
}

double FixSPHGridMove::memory_usage()
{
  return 3.0 * atom->nmax * sizeof(double);
}
