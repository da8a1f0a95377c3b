/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the per-particle columns of the pair loops.

   What the pair loops read of each local and ghost particle, refreshed
   every step, so that a loop does no division, pow or type lookup for it:
   one column per quantity, col[c][j] for j < nmax + LANES, so that the
   LANES consecutive particles of a neighbour window load as one vector per
   quantity. The j side of the force loop reads the mass-weighted columns
   (m p / rho^2, m / rho, m mu / rho), which saves it multiplications per
   pair. The last three columns are the pair loops' own sums, added to
   LAMMPS's arrays after a loop and left zero. The padding past nall is
   zero. Only the columns a deck needs have storage (used_set()); the others
   point to one shared column of zeros that nothing writes.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_COLUMNS_H
#define LMP_SPHGRID_COLUMNS_H

#include "pointers.h"
#include "sphgrid_model.h"
#include "sphgrid_simd.h"

namespace LAMMPS_NS {
namespace SPHGrid {

  class Columns : protected Pointers {
   public:
    enum Column {
      CX, CY, CZ,        // position
      CXM, CYM, CZM,     // position at the step's midpoint, x - dt/2 v (the continuity rate)
      CVX, CVY, CVZ,     // velocity
      CM,                // mass
      CPRHO2,            // p / rho^2
      CRHOINV,           // 1 / rho
      CMPRHO2,           // m p / rho^2
      CMRHOINV,          // m / rho
      CMMURHO,           // m mu / rho
      CMU,               // dynamic viscosity
      CH,                // smoothing length
      CC,                // sound speed (artificial viscosity only)
      CVVX, CVVY, CVVZ,  // velocity in the viscous term (walls only; Adami no-slip walls: extrapolated)
      CWALL,             // 1 for a particle of the wall group, else 0 (walls only)
      CRHO,              // density (density diffusion only)
      CVOL,              // volume m / rho (density diffusion and shifting only; 1 / rho for one mass)
      CGX, CGY, CGZ,     // the density gradient of the diffusion (antuono and fourtakas only)
      CSURFACE,          // 1 for a free-surface particle, else 0 (shifting only)
      CSUM0, CSUM1, CSUM2,
      NCOLUMNS
    };
    static_assert(NCOLUMNS <= 31, "a column set holds a bit per column");

    // particle i of a pair loop, loaded once per i
    struct Particle {
      double x[2], v[2];    // x and y of position and velocity
      double m, prho2, rhoinv, mu, z, vz, h, c;
      double xm[2], zm;     // midpoint position (the continuity rate)
      double vv[3];
      double wall;
      double rho, vol, g[3];    // density diffusion and shifting
      double surface;           // shifting
    };

    double *col[NCOLUMNS];

    Columns(class LAMMPS *lmp);
    ~Columns() override;
    // the columns a deck needs: a bit per column
    enum Optional { DIFFUSION = 1, GRADIENT = 2, SHIFTING = 4 };
    // (with one_mass, no mass-weighted columns: the loops leave m_j out)
    static int used_set(bool artificial, bool walls, int dim, int optional = 0, bool one_mass = false);
    // storage for n particles (and LANES of padding) of the columns in
    // used; true where the columns were (re)allocated
    bool grow(int n, int used);
    int capacity() const { return nmax; }

    // the positions, velocities and midpoints x - dt/2 v of n particles; with
    // x0 (the positions at the last prune: x0[k * x0_len + i], and h there
    // after the dim position columns when h varies), the drift since then
    // (sphgrid_windows.cpp), else 0; with viscous, the viscous velocity
    // columns too (v, until Walls sets the no-slip wall particles')
    double fill_motion(int n, const double *h, const double *x0, bigint x0_len, bool variable_h,
                       double kappa, bool viscous = false);
    // mass, viscosity and h
    void fill_constants(int n, const double *h, const Model &);
    // with walls: the wall flag
    void fill_wall_flags(int n, int wallbit);
    // zeros in the LANES past the last particle
    void pad(int n);
    // the density and volume columns of n particles from rho (density
    // diffusion, shifting); with one mass the volume column is 1 / rho (the
    // loops multiply by the one mass); with wallbit, a wall particle's volume
    // is its lattice cell m / rho0, not m over the Adami wall density, which
    // follows the fluid's pressure (shifting: a wall's volume does not pull
    // or push the fluid beside it)
    void volume_columns(int n, const double *rho, bool density, bool one_mass, const Model &model,
                        int wallbit = 0);

    // From the densities (and with eos, the pressures from them; else the
    // pressures given): 1/rho, p/rho^2, the j side of the force loop, m p/rho^2,
    // m/rho and m mu/rho, and with artificial viscosity the sound speed, of
    // particles from .. to - 1, in one pass; with one_mass the force loop
    // reads no mass-weighted columns.
    void density_columns(int from, int to, bool eos, const Model &, const double *rho, double *p,
                         bool artificial, bool one_mass);
    // the same from the pressures given, of the n particles index[0 .. n - 1]
    // (the wall particles)
    void density_columns_of(const int *index, int n, const Model &, const double *rho, const double *p,
                            bool artificial, bool one_mass);

    SPHGRID_INLINE Particle particle(int i) const
    {
      Particle q;
      q.x[0] = col[CX][i];
      q.x[1] = col[CY][i];
      q.z = col[CZ][i];
      q.v[0] = col[CVX][i];
      q.v[1] = col[CVY][i];
      q.vz = col[CVZ][i];
      q.m = col[CM][i];
      q.prho2 = col[CPRHO2][i];
      q.rhoinv = col[CRHOINV][i];
      q.mu = col[CMU][i];
      q.h = col[CH][i];
      q.c = col[CC][i];
      q.xm[0] = col[CXM][i];
      q.xm[1] = col[CYM][i];
      q.zm = col[CZM][i];
      q.vv[0] = col[CVVX][i];
      q.vv[1] = col[CVVY][i];
      q.vv[2] = col[CVVZ][i];
      q.wall = col[CWALL][i];
      q.rho = col[CRHO][i];
      q.vol = col[CVOL][i];
      q.g[0] = col[CGX][i];
      q.g[1] = col[CGY][i];
      q.g[2] = col[CGZ][i];
      q.surface = col[CSURFACE][i];
      return q;
    }

    double memory_usage() const;

   private:
    double *colstore;    // the storage of the used columns, then the zero column
    int columns_set;     // bit c: column c has storage
    int nmax;
    static int count(int set);    // the columns of a set
    template <int DIM, bool DRIFT, bool VISCOUS>
    double motion(int n, const double *h, const double *x0, bigint x0_len, const double *h0,
                       double kappa);
    // density_columns() of particle i from its pressure p
    SPHGRID_INLINE void density_row(int i, double r, double p, const Model &, bool artificial, bool one_mass);
    template <int G, bool MASS>
    void tait_columns(int from, int to, const Material &, const double *rho, double *p);
  };

  // The per-particle sums of a pass of its own (density gradient, shifting):
  // NMAX columns sum[c][i], i < nmax + LANES, zero but during a pass; the
  // owners' shares of the ghosts' sums come by reverse communication.
  class SumColumns : protected Pointers {
   public:
    static constexpr int NMAX = 28;
    // (with storage for the first ncol columns)
    SumColumns(class LAMMPS *lmp, const char *name, int ncol = NMAX);
    ~SumColumns() override;
    void grow(int n);
    double *const *col() const { return sum; }
    // the first ns columns of particles first .. first + n - 1 / added to list[]'s
    int pack(int first, int n, int ns, double *buf) const;
    void unpack(int n, const int *list, int ns, const double *buf);
    // zeros in the first ns columns of n particles and the padding
    void clear(int n, int ns);
    double memory_usage() const;

   private:
    const char *name;
    double *sum[NMAX];
    double *store;
    int nmax, ncol;
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
