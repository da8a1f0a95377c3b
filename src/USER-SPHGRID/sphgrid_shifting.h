/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: particle shifting, a pass of its own after the forces.

   The shift of Sun, Colagrossi, Marrone, Antuono & Zhang, Comput. Methods
   Appl. Mech. Engrg. 315 (2017) 25 (delta+-SPH), eq. 12, written as a
   shifting velocity that fix sphgrid adds to the drift of the next step,
   x^{n+1} = x^n + dt (v^{n+1/2} + u_s):
     u_s,i = -A U h_i s_i,
     s_i = sum_j [1 + R (W_ij / W(dx))^n] grad_i W_ij V_j,  R = 0.2, n = 4
   (V_j = m_j / rho_j, for a wall particle m_j / rho0, its lattice cell,
   since its Adami density follows the fluid's pressure; dx the mean
   particle spacing (m / rho0)^(1/d), U the largest fluid speed). With Sun's dt = CFL h / c0, his
   dr = -CFL Ma (2h)^2 s is dt u_s for A = 4 (support 2h, as Wendland's and
   the cubic's here). The anti-clustering term R (W/W(dx))^n is Monaghan's
   (J. Comput. Phys. 159 (2000) 290) tensile correction in Sun's form.

   Free surface (Marrone, Colagrossi, Le Touze & Graziani, J. Comput. Phys.
   229 (2010) 3652, the eigenvalue test; Lind, Xu, Stansby & Rogers, J. Comput.
   Phys. 231 (2012) 1499, sec. 3.3, the tangential shift): lambda_i, the
   smallest eigenvalue of B_i = sum_j (x_j - x_i) (x) grad_i W_ij V_j (1 in a
   full kernel, 0.97 on a lattice of h = 1.3 dx, about 1/2 on a free surface),
   below LAMBDA_SURFACE marks a surface particle. A particle within the
   support of a surface particle (or one itself) keeps only the part of its
   shift tangential to the surface, u_s - (u_s . n) n, with the normal
   n = -C_i / |C_i|, C_i = sum_j grad_i W_ij V_j: one row below a lattice's
   surface lambda is 0.90 and the full shift would push the row outward.
   Where no particle is a surface particle (a confined flow) that second
   pass is skipped. Wall particles (Adami walls) fill the kernel like fluid
   ones, so a fluid particle by a wall is not a surface particle; wall
   particles are not shifted. A shift toward a wall is not made: its part
   along C_w = sum_{j wall} grad_i W_ij V_j (which points to the wall) is
   removed where it points that way, so that neither a corner of a wall
   and a free surface nor a moving wall lets the shift carry a particle
   into the wall.

   A shifted particle takes the velocity of the flow at its new place, by
   the Taylor series of Lind et al. 2012 (eq. 13; Skillen et al., Comput.
   Methods Appl. Mech. Engrg. 265 (2013) 163): v += dt (u_s . grad) v, with
   the renormalised gradient grad v_i = [sum_j (v_j - v_i) (x) grad_i W_ij V_j] B_i^-1
   (B_i^-1 where det B_i > DET_MIN, else unrenormalised), so that the shift
   does not smear a shear layer, and the density of the flow there too,
   rho += dt u_s . grad rho with grad rho_i = B_i^-T sum_j (rho_j - rho_i)
   grad_i W_ij V_j (Lind et al. 2012, eq. 13, for every hydrodynamic
   variable): the continuity equation does not see the shift, and a particle
   shifted across a hydrostatic gradient would otherwise keep the density of
   its old depth (examples/flume).
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_SHIFTING_H
#define LMP_SPHGRID_SHIFTING_H

#include "pointers.h"
#include "sphgrid_columns.h"
#include "sphgrid_model.h"

#include <string>

namespace LAMMPS_NS {
namespace SPHGrid {

  class Shifting : protected Pointers {
   public:
    enum Kind { NONE, SUN };
    struct Settings {
      int kind = NONE;
      double A = 0.0;
      bool surface = true;    // the free-surface test and the tangential shift near a surface
      double max = 0.0;       // the cap of a step's shift |dt u_s| in mean particle spacings (0: none)
    };
    static constexpr double R = 0.2;              // Sun et al. 2017, eq. 12
    static constexpr int NPOWER = 4;              // the exponent n of (W/W(dx))^n
    static constexpr double LAMBDA_SURFACE = 0.55; // lambda below this: a surface particle (Marrone et al. 2010)

    Shifting(class LAMMPS *);
    ~Shifting() override;

    static bool parse(const std::string &word, int &kind);
    void set(const Settings &s) { settings = s; }
    bool on() const { return settings.kind != NONE; }
    double coefficient() const { return settings.A; }
    bool surface_test() const { return settings.surface; }
    double max_fraction() const { return settings.max; }

    // the sums per particle: B (upper triangle: 2d xx xy yy, 3d xx xy xz yy yz
    // zz), C (d), s (d), the velocity gradient's sum_j (v_j - v_i)_a grad_b W V_j
    // (d x d, a major), C_w (d, the wall particles' part of C), the density
    // gradient's sum_j (rho_j - rho_i) grad_i W V_j (d); sum[c][i]
    static int nsums(int dim) { return dim == 3 ? 27 : 15; }
    // the stride of fix sphgrid's shifting state per atom: u_s (3), the
    // velocity correction's rate (u_s . grad) v (3), the density's u_s . grad rho
    static constexpr int NSTATE = 7;
    static constexpr double DET_MIN = 0.05;
    SumColumns sums;
    // the mean particle spacing (m / rho0)^(1/d) of the fluid, over all ranks
    double spacing(const Model &, int groupbit) const;

    // the column of the near-surface count: after the sums
    static int near_column(int dim) { return nsums(dim); }
    // 1 in surface[i] for a surface particle of groupbit (not of wallbit), else
    // 0, for i < nlocal; returns their number on this rank
    int classify(int nlocal, int dim, int groupbit, int wallbit, double *surface) const;
    // u_s of the particles of groupbit (not of wallbit) into us[NSTATE i + k],
    // the rate of their velocity correction (u_s . grad) v into
    // us[NSTATE i + 3 + k] and that of their density u_s . grad rho into
    // us[NSTATE i + 6], u_s tangential where near (the near-surface column)
    // is set; with given, u_s is another term's (the transport velocity's),
    // already in us[NSTATE i + k], and only the corrections are made; the sums
    // are left zero for the next pass
    void finish(int nlocal, int nall, int dim, int groupbit, int wallbit, const double *h, double *us, bool near,
                bool given = false);

   private:
    Settings settings;
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
