/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: smoothed particle hydrodynamics with per-particle smoothing
   length and the grid neighbour search of Afanasiev, Makarchuk & Popov.

   The one kernel implementation of the package. Every style (pair, fix,
   compute) evaluates W and grad W through this file.

   Kernels are written W(r, h) = sigma_d / h^d * f(q), q = r / h, with a
   support of kappa * h. Shapes and normalisations (checked by numerical
   integration, see doc/src/pair_sphgrid.rst):
     cubic spline M4      Monaghan & Lattanzio, A&A 149 (1985) 135;
                          Liu & Liu, "Smoothed Particle Hydrodynamics" (2003) eq. 3.23
     quintic spline M6    Morris, Fox & Zhu, J. Comput. Phys. 136 (1997) 214, eq. 7
     Wendland C2, C4      Wendland, Adv. Comput. Math. 4 (1995) 389;
                          Dehnen & Aly, MNRAS 425 (2012) 1068, table 1
   The pair kernel of particles i and j is W(r_ij, (h_i + h_j) / 2): it is
   symmetric in i and j (so momentum is conserved exactly) and, for a support
   of 2h, reaches exactly r_ij = h_i + h_j, the paper's criterion.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_KERNEL_H
#define LMP_SPHGRID_KERNEL_H

#include <string>
#include <type_traits>

namespace LAMMPS_NS {
namespace SPHGrid {

  static constexpr double MY_PI_ = 3.14159265358979323846;

  // Each shape gives, for q < kappa, f(q) = f_inside(q) and
  // f'(q)/q = dfq_scale * dfq_inside(q), and dfq_r(r, hinv) = dfq_inside(r hinv)
  // in the fewest operations its polynomial allows (what the pair loops call)
  // (so that grad_i W = sigma/h^(d+2) * f'(q)/q * r_ij) and sigma_d for
  // d = 2, 3. f'(q)/q is bounded at q = 0 for every shape. The _inside
  // forms check no support: the pair loops have checked it. The constant factor
  // dfq_scale is folded into sigma / h^(d+2) once, outside the loop.

  struct CubicSpline {
    static constexpr double kappa = 2.0;
    static constexpr const char *name = "cubic";
    static constexpr double sigma2 = 10.0 / (7.0 * MY_PI_);
    static constexpr double sigma3 = 1.0 / MY_PI_;
    static inline double f_inside(double q)
    {
      const double t = 2.0 - q;
      return q < 1.0 ? 1.0 - 1.5 * q * q + 0.75 * q * q * q : 0.25 * t * t * t;
    }
    static constexpr double dfq_scale = 1.0;
    static inline double dfq_inside(double q)
    {
      if (q < 1.0) return -3.0 + 2.25 * q;
      const double t = 2.0 - q;
      return -0.75 * t * t / q;
    }
    static inline double dfq_r(double r, double hinv) { return dfq_inside(r * hinv); }
  };

  struct QuinticSpline {
    static constexpr double kappa = 3.0;
    static constexpr const char *name = "quintic";
    static constexpr double sigma2 = 7.0 / (478.0 * MY_PI_);
    static constexpr double sigma3 = 1.0 / (120.0 * MY_PI_);
    static inline double p5(double t) { return t > 0.0 ? t * t * t * t * t : 0.0; }
    static inline double p4(double t) { return t > 0.0 ? t * t * t * t : 0.0; }
    static inline double f_inside(double q) { return p5(3.0 - q) - 6.0 * p5(2.0 - q) + 15.0 * p5(1.0 - q); }
    static constexpr double dfq_scale = 1.0;
    static inline double dfq_inside(double q)
    {
      // f'(q)/q; near q = 0 the three terms cancel to O(q), so use the limit f''(0) = -120
      if (q < 1.0e-8) return -120.0;
      return (-5.0 * p4(3.0 - q) + 30.0 * p4(2.0 - q) - 75.0 * p4(1.0 - q)) / q;
    }
    static inline double dfq_r(double r, double hinv) { return dfq_inside(r * hinv); }
  };

  struct WendlandC2 {
    static constexpr double kappa = 2.0;
    static constexpr const char *name = "wendland/c2";
    static constexpr double sigma2 = 7.0 / (4.0 * MY_PI_);
    static constexpr double sigma3 = 21.0 / (16.0 * MY_PI_);
    static inline double f_inside(double q)
    {
      const double t = 1.0 - 0.5 * q, t2 = t * t;
      return t2 * t2 * (2.0 * q + 1.0);
    }
    static constexpr double dfq_scale = -5.0;
    static inline double dfq_inside(double q)
    {
      const double t = 1.0 - 0.5 * q;
      return t * t * t;
    }
    // t = 1 - r (hinv / 2): one multiply-add for q and t (hinv / 2 is
    // exact, so this is 1 - q/2 rounded once)
    static inline double dfq_r(double r, double hinv)
    {
      const double t = 1.0 - r * (0.5 * hinv);
      return t * t * t;
    }
  };

  struct WendlandC4 {
    static constexpr double kappa = 2.0;
    static constexpr const char *name = "wendland/c4";
    static constexpr double sigma2 = 9.0 / (4.0 * MY_PI_);
    static constexpr double sigma3 = 495.0 / (256.0 * MY_PI_);
    static inline double f_inside(double q)
    {
      const double t = 1.0 - 0.5 * q, t2 = t * t, t6 = t2 * t2 * t2;
      return t6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0);
    }
    static constexpr double dfq_scale = -14.0 / 3.0;
    static inline double dfq_inside(double q)
    {
      const double t = 1.0 - 0.5 * q, t2 = t * t;
      return (1.0 + 2.5 * q) * (t2 * t2 * t);
    }
    static inline double dfq_r(double r, double hinv) { return dfq_inside(r * hinv); }
  };

  // Evaluation for a fixed shape and dimension: the form the pair loops inline.
  template <int DIM, class SHAPE> struct KernelEval {
    static constexpr double sigma = (DIM == 2) ? SHAPE::sigma2 : SHAPE::sigma3;
    static inline double hpow(double hinv)
    {
      return (DIM == 2) ? hinv * hinv : hinv * hinv * hinv;
    }
    // W(r, h)
    static inline double w(double r, double hinv) { return r * hinv < SHAPE::kappa ? w_inside(r, hinv) : 0.0; }
    // W for r inside the support, what the pair loops call after their own support test
    static inline double w_inside(double r, double hinv) { return sigma * hpow(hinv) * SHAPE::f_inside(r * hinv); }
    // (dW/dr) / r, so that grad_i W_ij = gradient_factor * (x_i - x_j)
    static inline double gradient_factor(double r, double hinv)
    {
      return r * hinv < SHAPE::kappa ? gradient_factor_inside(r, hinv) : 0.0;
    }
    // the same for r inside the support (r < kappa h): what the pair loops
    // call after their own support test. sigma * dfq_scale is a constant and
    // (for one h) the factor of h a loop invariant: one multiplication per
    // pair besides the shape's polynomial
    static inline double gradient_factor_inside(double r, double hinv)
    {
      return gradient_scale(hinv) * SHAPE::dfq_r(r, hinv);
    }
    // its factor of h, sigma dfq_scale / h^(d+2): gradient_factor_inside(r, hinv)
    // = gradient_scale(hinv) * SHAPE::dfq_r(r, hinv), for loops that fold
    // more constants into it
    static inline double gradient_scale(double hinv) { return sigma * SHAPE::dfq_scale * (hpow(hinv) * hinv * hinv); }
  };

  // The run-time handle every style holds: which shape, which dimension.
  class Kernel {
   public:
    enum Type { CUBIC = 0, QUINTIC, WENDLAND_C2, WENDLAND_C4, NTYPES };

    Kernel() : type(WENDLAND_C2), dim(3) {}
    Kernel(Type t, int d) : type(t), dim(d) {}

    // Parse a kernel keyword; false when it names no kernel.
    static bool parse(const std::string &word, Type &t);
    static const char *name_of(Type t);
    static std::string names();    // "cubic, quintic, wendland/c2, wendland/c4"

    const char *name() const { return name_of(type); }
    double support() const;        // kappa: the support radius in units of h
    double value(double r, double h) const;
    double gradient_factor(double r, double h) const;

    // Call fn(std::integral_constant<int, DIM>{}, SHAPE{}) for this kernel's
    // dimension and shape (a generic lambda takes them as auto dim, auto shape:
    // decltype(dim)::value, decltype(shape))
    template <class FN> void dispatch(FN &&fn) const
    {
      if (dim == 2) dispatch_dim<2>(fn);
      else dispatch_dim<3>(fn);
    }

    Type type;
    int dim;

   private:
    template <int DIM, class FN> void dispatch_dim(FN &fn) const
    {
      const std::integral_constant<int, DIM> d;
      switch (type) {
        case CUBIC: fn(d, CubicSpline{}); break;
        case QUINTIC: fn(d, QuinticSpline{}); break;
        case WENDLAND_C2: fn(d, WendlandC2{}); break;
        default: fn(d, WendlandC4{}); break;
      }
    }
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
