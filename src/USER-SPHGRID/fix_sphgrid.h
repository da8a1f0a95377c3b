/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: fix sphgrid, the central fix. It owns the per-particle SPH
   state (density, its rate, pressure, smoothing length) in stock LAMMPS
   per-atom storage, advances x, v and density by kick-drift-kick, sets an
   adaptive time step, and stops a run whose state became unphysical.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(sphgrid,FixSPHGrid);
// clang-format on
#else

#ifndef LMP_FIX_SPHGRID_H
#define LMP_FIX_SPHGRID_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

namespace SPHGrid {
  struct Model;
  struct StateCheck;
}    // namespace SPHGrid

class FixSPHGrid : public Fix {
 public:
  FixSPHGrid(class LAMMPS *, int, char **);
  ~FixSPHGrid() override;
  int setmask() override;
  void post_constructor() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void final_integrate() override;
  void end_of_step() override;
  void reset_dt() override;
  double compute_vector(int) override;

  // called by pair sphgrid before it sizes its cut-off: give h and rho to
  // atoms that have none yet, and check that every h is positive
  void init_state(const SPHGrid::Model &);
  // continuity density: rho += dt drho, between pair sphgrid's rate and force passes
  void advance_density();
  // particle shifting (sphgrid_shifting.h): pair sphgrid writes the shifting
  // velocity u_s of each local atom and (u_s . grad) v after its forces, and
  // the next drift adds dt (u_s . grad) v to v and moves the atom by
  // dt (v + u_s); the atoms' order does not change in between, so the array
  // is not carried with them
  // cap: the largest shift of a step |dt u_s| (a length; 0: none)
  void use_shifting(bool on, double cap)
  {
    shifting = on;
    shift_cap = cap;
  }
  double *shift_velocity();

  // per-atom state, re-fetched by every user (the arrays move when atoms grow)
  double *rho() const;
  double *drho() const;
  double *pressure() const;
  double *h() const;

  // time-step limits of Morris, Fox & Zhu 1997, eq. 25-27 (times the safety factor)
  struct Limits {
    double cfl, viscous, force;
    double min() const;
    const char *which() const;
  };
  Limits limits();

 protected:
  double h_default;
  int adaptive;
  double c_cfl, c_viscous, c_force, safety, dtmax, dtmin;
  double density_limit;
  int check_every;
  double dtv, dtf;
  char *id_h, *id_state;
  int index_rho, index_drho, index_p, index_h;
  const SPHGrid::Model *model;    // pair sphgrid's (Pair::extract)
  Limits last;
  bigint laststep;
  bool first_step_checked;
  bigint density_step;    // the step whose density advance is due, or -1
  bigint checked_step;    // the last step whose state final_integrate() checked
  bool shifting;
  double shift_cap;
  double *vshift;         // u_s, (u_s . grad) v and u_s . grad rho of the local atoms (Shifting::NSTATE per atom)
  int nmax_shift;

  void warn_if_above_limits(const char *);

  void find_state();
  int half_step(bool drift, bool check);
  template <int DIM, bool DRIFT, bool CHECK, bool RMASS, bool SHIFT, bool ONE, bool WALLS>
  int half_step(SPHGrid::StateCheck);
  SPHGrid::StateCheck state_check(std::vector<double> &tables) const;
  bool check_due() const;
  void check_state();
  void report_state(int bad);
  void set_timestep(double);
};

}    // namespace LAMMPS_NS

#endif
#endif
