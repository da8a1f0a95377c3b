/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: fix sphgrid/move, prescribed motion of a group of wall
   particles (lids, pistons, wave paddles, stirrers) that stays exact when
   fix sphgrid's adaptive time step changes dt: positions and velocities
   are functions of the simulated time, not of the step count.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(sphgrid/move,FixSPHGridMove);
// clang-format on
#else

#ifndef LMP_FIX_SPHGRID_MOVE_H
#define LMP_FIX_SPHGRID_MOVE_H

#include "fix.h"

#include <string>

namespace LAMMPS_NS {

class FixSPHGridMove : public Fix {
 public:
  FixSPHGridMove(class LAMMPS *, int, char **);
  ~FixSPHGridMove() override;
  int setmask() override;
  void init() override;
  void initial_integrate(int) override;
  void reset_dt() override {}    // allowed: the motion is a function of time
  double memory_usage() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int maxsize_restart() override { return 4; }
  int size_restart(int) override { return 4; }

 protected:
  enum Style { LINEAR, WIGGLE, ROTATE, VARIABLE };
  int style;
  double vel[3];        // linear: velocity; wiggle: amplitude
  double omega;         // wiggle, rotate: 2 pi / period
  double point[3], axis[3];    // rotate: a point on the axis, the unit axis
  std::string vname[3];        // variable: equal-style velocity variables ("" for 0)
  int vvar[3];
  double t0;            // the simulated time at which x0 was taken
  double **x0;          // per atom: the unwrapped position at t0

  double now() const;
  // position (unwrapped) and velocity of an atom of x0 at time t (closed forms)
  void motion(const double *x0i, double t, double *x, double *v) const;
  void rotate(const double *r, double angle, double *out) const;
  void variable_velocity(double *v);
};

}    // namespace LAMMPS_NS

#endif
#endif
