/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: per-type material of weakly compressible SPH: the equation
   of state and the dynamic viscosity. Shared by the pair style (pressure,
   Adami wall density), the fix (time-step limits) and the compute.

   Tait:   p = B ((rho/rho0)^gamma - 1) + p_b,  B = c0^2 rho0 / gamma
           (Monaghan, J. Comput. Phys. 110 (1994) 399, eq. 3.3; Batchelor 1967)
   linear: p = c0^2 (rho - rho0) + p_b   (Morris, Fox & Zhu 1997, eq. 10)
   Sound speed c = sqrt(dp/drho); the inverse rho(p) gives the wall density of
   Adami, Hu & Adams, J. Comput. Phys. 231 (2012) 7057, eq. 28.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_MATERIAL_H
#define LMP_SPHGRID_MATERIAL_H

#include <cmath>

namespace LAMMPS_NS {
namespace SPHGrid {

  struct Material {
    enum EOS { NONE = 0, TAIT, LINEAR };
    int eos = NONE;
    double rho0 = 0.0;     // reference density
    double c0 = 0.0;       // reference sound speed
    double gamma = 7.0;    // Tait exponent
    double pb = 0.0;       // background pressure
    double mu = 0.0;       // dynamic viscosity
    double B = 0.0;        // Tait stiffness c0^2 rho0 / gamma (derived)
    int igamma = 0;        // gamma when it is a whole number 1..16 (derived), else 0

    bool is_set() const { return eos != NONE; }
    void finish()
    {
      B = (eos == TAIT) ? c0 * c0 * rho0 / gamma : c0 * c0;
      igamma = (gamma >= 1.0 && gamma <= 16.0 && gamma == std::floor(gamma)) ? (int) gamma : 0;
    }

    // x^gamma: by repeated squaring for a whole gamma (the usual 7: four
    // multiplications, exact to round-off), else pow
    double gamma_power(double x) const
    {
      if (!igamma) return std::pow(x, gamma);
      double r = 1.0, b = x;
      for (int e = igamma; e; e >>= 1) {
        if (e & 1) r *= b;
        b *= b;
      }
      return r;
    }

    // gamma_power() for a gamma G known at compile time: the same
    // multiplications in the same order, in a form a vector loop takes
    // (unrolled by the template: a loop inside a vector loop keeps it scalar)
    template <int E> static inline double power_step(double r, double b)
    {
      if constexpr (E == 0) return r;
      else return power_step<(E >> 1)>((E & 1) ? r * b : r, b * b);
    }
    template <int G> static inline double whole_power(double x) { return power_step<G>(1.0, x); }

    // the Tait law from (rho/rho0)^gamma: the one place it is written (the
    // vector loop of the Tait columns calls it too)
    static inline double tait(double B, double power, double pb) { return B * (power - 1.0) + pb; }
    double pressure(double rho) const
    {
      if (eos == TAIT) return tait(B, gamma_power(rho / rho0), pb);
      return B * (rho - rho0) + pb;
    }
    double sound_speed(double rho) const
    {
      if (eos == TAIT) return c0 * std::pow(rho / rho0, 0.5 * (gamma - 1.0));
      return c0;
    }
    // inverse of pressure(); a tension below the Tait limit -B + p_b maps to rho -> 0
    double density(double p) const
    {
      if (eos == TAIT) {
        const double base = (p - pb) / B + 1.0;
        return base > 0.0 ? rho0 * std::pow(base, 1.0 / gamma) : 0.0;
      }
      return rho0 + (p - pb) / B;
    }
    double kinematic_viscosity() const { return mu / rho0; }
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
