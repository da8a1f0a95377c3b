/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: pair sphgrid, weakly compressible SPH with a smoothing
   length per particle, on LAMMPS's binned neighbour lists sized as the
   grid of Afanasiev, Makarchuk & Popov (cells of kappa h_max (1 + eps)).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(sphgrid,PairSPHGrid);
// clang-format on
#else

#ifndef LMP_PAIR_SPHGRID_H
#define LMP_PAIR_SPHGRID_H

#include "pair.h"
#include "sphgrid_kernel.h"
#include "sphgrid_material.h"

#include <utility>

namespace LAMMPS_NS {

class FixSPHGrid;

class PairSPHGrid : public Pair {
 public:
  PairSPHGrid(class LAMMPS *);
  ~PairSPHGrid() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void *extract(const char *, int &) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;
  void finish() override;

  // the terms a deck switches on; each is a template bit of the pair loop
  enum Term {
    VISCOSITY = 1,     // Morris viscosity (some type has mu > 0)
    ARTIFICIAL = 2,    // Monaghan artificial viscosity
    WALL = 4,          // Adami walls
    VARIABLE_H = 8,    // h differs between particles (else hbar = h for every pair)
    ONE_MASS = 16,     // one mass and one viscosity for every particle (no m_j per pair)
    NTERMS = 32
  };

  const SPHGrid::Kernel &kernel() const { return kern; }
  const SPHGrid::Material &material(int type) const { return mat[type]; }
  bool continuity() const { return density_mode == CONTINUITY_DENSITY; }
  double hmax() const { return h_max; }
  double hmax_type(int type) const { return htype[type]; }
  bool uniform_h() const { return h_min == h_max; }
  int wall_groupbit() const { return wallbit; }
  // the wall colours of the fluid particles at the last force evaluation, as
  // one array: particle i's at [stride * i] (no walls: nullptr)
  const double *wall_colours(int &stride) const
  {
    stride = 8;
    return wallsum ? &wallsum[0][0] : nullptr;
  }
  // a fluid particle whose wall colour exceeds this lies inside the wall, beyond
  // the 7/8 of a 3d corner plus the few per cent of a lattice's kernel sum
  static constexpr double WALL_INSIDE = 0.9;

 protected:
  enum { CONTINUITY_DENSITY, SUMMATION_DENSITY };
  enum { NO_VISCOSITY, MORRIS_VISCOSITY };
  enum { NO_WALL, ADAMI_NOSLIP, ADAMI_FREESLIP };
  enum { BINS_PAPER, BINS_LAMMPS };
  enum CommStage { COMM_RHO, COMM_WALLSUM, COMM_WALLSTATE, COMM_DRHO };

  SPHGrid::Kernel kern;
  int density_mode, viscosity_mode, wall_mode, bins_mode;
  double av_alpha, av_beta;
  double eps;     // the paper's cell margin
  double eta;     // viscous regularisation eta / hbar
  double wall_accel[3];
  int wallgroup, wallbit;
  char *wallgroup_name;

  SPHGrid::Material *mat;    // per type, 1..ntypes
  double h_max;              // largest h over all ranks when the lists were sized
  double h_min;              // smallest h: equal to h_max selects the uniform-h pair loop
  double one_mass, one_mu;   // the mass and viscosity every particle has (ONE_MASS), else 0
  bool one_mass_term;        // find_one_mass() of this step (compute())
  bool find_one_mass();
  double h_mean;             // mean h
  double *htype;             // per type: largest h (sizes the pair cut-offs)
  double *htype_mean;        // per type: mean h
  double binsize_set;        // bin size this style last gave neighbor (0: none)

  FixSPHGrid *fix;
  int nmax;
  // What the pair loops read of each local and ghost particle, refreshed
  // every step, so that a loop does no division, pow or type lookup for it:
  // one column per quantity, col[c][j] for j < nmax + LANES, so that the
  // LANES consecutive particles of a neighbour window load as one vector per
  // quantity. The j side of the force loop reads the mass-weighted columns
  // (m p / rho^2, m / rho, m mu / rho), which saves it multiplications per
  // pair. The last three columns are the pair loops' own sums, added to
  // LAMMPS's arrays after a loop. The padding past nall is zero. Only the
  // columns a deck needs have storage (column_used()); the others point to
  // one shared column of zeros that nothing writes.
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
    CSUM0, CSUM1, CSUM2,
    NCOLUMNS
  };
  static_assert(NCOLUMNS <= 31, "columns_set holds a bit per column");
  double *col[NCOLUMNS];
  double *colstore;          // the storage of the used columns, then the zero column
  int columns_set;           // bit c: column c has storage
  bool column_used(int c) const;
  // particle i of a pair loop, loaded once per i
  struct Particle {
    double x[2], v[2];    // x and y of position and velocity
    double m, prho2, rhoinv, mu, z, vz, h, c;
    double xm[2], zm;     // midpoint position (the continuity rate)
    double vv[3];
    double wall;
  };
  Particle particle(int i) const;

  // Neighbour windows, built from LAMMPS's half list after each of its
  // builds: the j of particle ii's list, sorted, in windows of LANES
  // consecutive indices [first, first + LANES), with a bit per lane for the j
  // of the list. With sorted atoms the j of one list come in runs of
  // consecutive indices, so a window loads as one vector per column where a
  // block of the list would gather LANES records.
  // A window with fewer than WINDOW_MIN pairs is not kept: its j are
  // gathered in blocks of LANES (the rest), where a window would cost more.
  struct Windows {
    int *start;             // windows of list entry ii: start[ii] .. start[ii + 1] - 1
    int *first;             // first j of each window
    unsigned char *bits;    // lane k holds a pair: bit k
    int *rest_start;        // the rest of list entry ii: rest[rest_start[ii] .. rest_start[ii + 1] - 1]
    int *rest;
    int start_max, win_max, rest_max;    // allocated lengths
    void reserve(class Memory *, int nstart, int nwin, int nrest);
    void destroy(class Memory *);
  };
  Windows listwin;      // the whole list
  Windows prunedwin;    // the pairs of the list within the support + prune_margin
  const Windows *win;   // what the pair loops walk: prunedwin, or listwin without pruning
  bigint win_ncalls;    // neighbor->ncalls of the list the windows were built from
  bigint win_pairs;     // candidates of the list
  void build_windows();
  void window_statistics();
  template <class BODY> void for_neighbors(int ii, int i, BODY &&body) const;

  // Pruning (the dynamic pruning of GROMACS's buffered pair lists: Pall et
  // al., J. Chem. Phys. 153, 134110, 2020): LAMMPS's list holds the pairs within the support +
  // skin at its build, for as many steps as no particle moves skin/2. Between
  // its builds the pair loops walk only the pairs that were within the
  // support + margin at the last prune, pruned again once the particles'
  // drift since then (twice the largest displacement, plus kappa times the
  // largest change of h) reaches the margin.
  enum { PRUNE_AUTO, PRUNE_NO, PRUNE_MARGIN };
  int prune_mode;
  double prune_user;      // the margin of prune <distance>
  double prune_margin;    // margin of the current pruned windows
  double prune_rate;      // drift per step over the last prune interval (auto: sets the margin)
  bigint prune_step;      // step of the last prune
  double *xprune;         // x, y, z and h at the last prune: 4 columns of xprune_len
  bigint xprune_len;
  double last_drift;      // the drift at the last check, at step last_drift_step
  bigint last_drift_step;
  bool drift_tracked;     // xprune holds the positions of the last prune of this list
  bigint list_step, list_life;    // step of LAMMPS's last list build; steps the list before it served
  bigint nprune, nrebuild, nsteps_run;    // prunes, list builds and steps of this run (finish())
  void prune_windows(double margin);
  template <bool VARH> void prune_windows(double margin);
  void prune_if_needed(bool fresh, bool tracked);

  double **wallsum;     // Adami sums per wall particle: W, pW, rho r W (3), v W (3)
  double **vwall;       // wall velocity seen by the viscous term
  CommStage stage;

  void allocate();
  void h_statistics();
  void warn_search_cost();
  bool grow(int);
  void prepare_particles(int n, bool track, bool constants);
  template <int DIM, bool DRIFT> double fill_columns(int n);
  void prepare_state(int n);
  void density_columns(int from, int to, bool eos);
  template <int G, bool MASS> void tait_density_columns(int from, int to);
  // the whole Tait exponents with a vector loop of their own
  static constexpr int TAIT_WHOLE_GAMMA_MAX = 8;
  template <bool MASS, int... G>
  bool call_tait_columns(int igamma, int from, int to, std::integer_sequence<int, G...>);
  void density_summation();
  void density_rate();
  void wall_state();
  void forces();

  template <bool ONE, class G> void symmetric_pair_sum(double *out, double scale, bool add, G &&g);
  template <int DIM, class SHAPE, bool VARH> void eval_density();
  template <int DIM, class SHAPE> void eval_wall();
  template <int DIM, class SHAPE> void call_rate();
  template <int DIM, class SHAPE, int TERMS> void eval_rate();
  template <int DIM, class SHAPE, int TERMS> void eval_forces();
  template <int DIM, class SHAPE, int... T>
  void call_forces(int terms, std::integer_sequence<int, T...>);

  friend struct DensityCall;
  friend struct RateCall;
  friend struct WallCall;
  friend struct ForceCall;
};

}    // namespace LAMMPS_NS

#endif
#endif
