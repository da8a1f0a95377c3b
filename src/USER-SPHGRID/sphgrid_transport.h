/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the transport-velocity formulation of Adami, Hu & Adams,
   J. Comput. Phys. 241 (2013) 292 (their eq. 13 and sec. 2.4), a term of
   the force pass.

   The particles move with a transport velocity u~ = v + u_s instead of v:
     x^{n+1} = x^n + dt (v^{n+1/2} + u_s),   u_s = dt/2 a_b^n,
   where a_b is the acceleration a constant background pressure p_b = P rho0 c0^2
   (P the keyword's value, rho0 c0^2 of the particle's material) would
   give (Adami et al.'s -(p_b / m_i) sum_j (V_i^2 + V_j^2) grad_i W_ij, here
   in the pressure term's symmetric form):
     a_b,i = -p_b sum_j m_j (1 / rho_i^2 + 1 / rho_j^2) grad_i W_ij.
   A constant pressure exerts no force on the fluid, but on a disordered
   particle set its SPH gradient does not vanish and points from crowded to
   sparse regions: moving the particles by it, and not the velocity, keeps
   them evenly spread with the momentum untouched. The force pass sums a_b
   beside the pressure force (a few operations per pair, the same kernel
   gradient), and fix sphgrid adds u_s to the next drift (as a shifting
   velocity, with no velocity or density correction). Wall particles (Adami
   walls) fill the kernel and are not moved.

   The extra stress: a particle that moves with u~ instead of v sees
   d~v/dt = dv/dt + (u_s . grad) v, the material derivative plus the
   advection by u_s, which Adami et al. take out with the extra stress
   A = rho v (u~ - v) of their momentum equation, (1/rho) div A =
   (u_s . grad) v + v div(rho u_s) / rho. Here (correct yes, the default)
   its advective part is made in the non-conservative form of particle
   shifting, Lind, Xu, Stansby & Rogers, J. Comput. Phys. 231 (2012) 1499,
   eq. 13: v += dt (u_s . grad) v and rho += dt u_s . grad rho, with the
   renormalised gradients of sphgrid_shifting.h (its sums pass; the
   continuity equation does not see u_s either). Left out: the part
   v div(rho u_s) / rho, of second order in the disorder. With correct no
   the particles move by u_s and carry their v and rho unchanged: one pass
   cheaper, and as accurate on examples/taylor-green.
   With walls it needs density summation (Adami et al.'s density, which
   follows the particles): with the continuity density the lid-driven
   cavity loses its vortex, with or without the correction
   (examples/cavity; pair sphgrid warns).

   pair sphgrid owns the communication: with newton on, the ghosts' shares
   of the sums come back by a reverse communication of dim values.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_TRANSPORT_H
#define LMP_SPHGRID_TRANSPORT_H

#include "pointers.h"
#include "sphgrid_columns.h"
#include "sphgrid_model.h"

namespace LAMMPS_NS {
namespace SPHGrid {

  class Transport : protected Pointers {
   public:
    struct Settings {
      double pb = 0.0;       // the background pressure p_b in units of rho0 c0^2 (0: off)
      bool correct = true;   // the velocity and density of a moved particle corrected (below)
    };

    Transport(class LAMMPS *);
    ~Transport() override;
    void set(const Settings &s) { settings = s; }
    bool on() const { return settings.pb > 0.0; }
    double background_pressure() const { return settings.pb; }
    // on, with the velocity and density corrections (the shifting's sums pass)
    bool corrected() const { return on() && settings.correct; }

    // the force pass's sums per particle: m_i a_b / p_b / ftm2v (dim columns), sum[k][i]
    SumColumns sums;
    // u_s = dt/2 a_b of the particles of groupbit (not of wallbit) into
    // us[stride i + k], their velocity and density corrections (us[stride i
    // + 3 ...]) zero; the sums are left zero for the next pass
    void finish(const Model &, int nlocal, int nall, int dim, int groupbit, int wallbit, double dt,
                double *us, int stride);

   private:
    Settings settings;
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
