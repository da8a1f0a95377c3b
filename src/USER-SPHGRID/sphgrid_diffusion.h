/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: density diffusion (delta-SPH), a term of the continuity rate.

     drho_i/dt += D sum_j hbar psi_ji . grad_i W_ij V_j,   V_j = m_j / rho_j,
     psi_ji = 2 [(rho_j - rho_i) - 1/2 (G_i + G_j) . (x_j - x_i)] (x_j - x_i) / r_ij^2
   with D = delta c0 (c0 the largest reference sound speed of the materials)
   and G the density gradient the diffusion must leave alone:
     molteni    G = 0: Molteni & Colagrossi, Comput. Phys. Commun. 180 (2009)
                861, eq. 11 (psi = 2 (rho_j - rho_i) r_ji / r^2)
     antuono    G = <grad rho>^L, the renormalised gradient
                  G_i = L_i sum_j (rho_j - rho_i) grad_i W_ij V_j,
                  L_i = [sum_j (x_j - x_i) (x) grad_i W_ij V_j]^-1
                Antuono, Colagrossi, Marrone & Molteni, Comput. Phys.
                Commun. 181 (2010) 532, eq. 5-6; Antuono, Colagrossi &
                Marrone, Comput. Phys. Commun. 183 (2012) 2570, eq. 10:
                exact for a linear density field, such as the hydrostatic one
     fourtakas  G_i = rho_i g / c_i^2 (c_i^2 = dp/drho at rho_i), the local
                gradient of the hydrostatic density for the body acceleration
                g (pair_style sphgrid accel), which dp = rho g . dx and
                dp = c^2 drho give: Fourtakas, Dominguez, Vacondio & Rogers,
                Comput. Fluids 190 (2019) 346, eq. 20-21. Their
                rho^H_ji = rho0 [(1 + rho0 g z_ji / B)^(1/gamma) - 1] is the
                same gradient taken at the free surface (rho = rho0); taken at
                rho_i instead, the pair's bracket below is the trapezoidal
                rule's error of the hydrostatic profile, O((g r / c^2)^3) rho,
                at every depth (with rho0 / c0^2 the floor of a Tait column
                at c0^2 = 100 g H sees a gradient 4.7 % too small)
   Sign: with grad_i W_ij = F (x_i - x_j), F < 0, a pair adds
     -2 D hbar [(rho_j - rho_i) + 1/2 (G_i + G_j) . (x_i - x_j)] F V_j
   to i and the opposite times V_i to j (the term conserves sum_i V_i drho_i).

   Which pairs: fluid-fluid only; a pair with a wall particle (Adami walls)
   is left out of the diffusion and of L and the gradient, as DualSPHysics
   and Fourtakas et al. do, so that the wall's extrapolated density does not
   diffuse into the fluid. A particle whose L is near singular (det < DET_MIN:
   fewer than about half its kernel filled, a splash) gets G = 0, i.e.
   Molteni's term.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_DIFFUSION_H
#define LMP_SPHGRID_DIFFUSION_H

#include "pointers.h"
#include "sphgrid_columns.h"
#include "sphgrid_model.h"

#include <string>

namespace LAMMPS_NS {
namespace SPHGrid {

  class Diffusion : protected Pointers {
   public:
    enum Kind { NONE, MOLTENI, ANTUONO, FOURTAKAS };
    struct Settings {
      int kind = NONE;
      double delta = 0.0;
    };
    // det L^-1 below this: G = 0 (an isolated or splashing particle)
    static constexpr double DET_MIN = 0.05;

    Diffusion(class LAMMPS *);
    ~Diffusion() override;

    // "molteni", "antuono", "fourtakas" or "none"; false for another word
    static bool parse(const std::string &word, int &kind);
    static const char *name_of(int kind);
    void set(const Settings &s) { settings = s; }
    bool on() const { return settings.kind != NONE; }
    // the terms that read the gradient columns
    bool has_gradient() const { return settings.kind == ANTUONO || settings.kind == FOURTAKAS; }
    bool renormalised() const { return settings.kind == ANTUONO; }
    int kind() const { return settings.kind; }
    double delta() const { return settings.delta; }
    // 2 delta c0: the factor of hbar psi . grad W V of a pair
    double coefficient(const Model &) const;

    // Antuono's gradient: the sums of L^-1 (symmetric) and of the
    // unrenormalised gradient, per particle: sum[c][i], nsums(dim) columns
    static int nsums(int dim) { return dim == 3 ? 9 : 5; }
    SumColumns sums;
    // G_i = L_i g_i for i < nlocal into G[0..dim-1] (0 for a wall particle
    // or det < DET_MIN); the sums are left zero for the next pass
    // (vscale: the factor of the volumes the sums were taken with, the one
    // mass where the volume column is 1 / rho; det L^-1 is tested at the
    // true volumes, G does not depend on it)
    void finish_gradient(int nlocal, int nall, int dim, int wallbit, double *const *G, double vscale = 1.0);
    // Fourtakas: G_i = rho_i g / c^2(rho_i) of i's material, for i < n
    void hydrostatic_gradient(int n, int dim, const Model &, const double *accel, int wallbit, const double *rho,
                              double *const *G) const;

   private:
    Settings settings;
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
