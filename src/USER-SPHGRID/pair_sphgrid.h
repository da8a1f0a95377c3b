/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: pair sphgrid, weakly compressible SPH with a smoothing
   length per particle, on LAMMPS's binned neighbour lists sized as the
   grid of Afanasiev, Makarchuk & Popov (cells of kappa h_max (1 + eps)).

   The pair orders the passes of a step (compute()) and owns the pieces:
     Model            kernel, materials, density mode, h statistics (sphgrid_model.h)
     Grid             h statistics and the paper's cells as LAMMPS bins (sphgrid_grid.*)
     Columns          what the pair loops read of each particle (sphgrid_columns.*)
     NeighborWindows  the list as vector windows, and its pruning (sphgrid_windows.*)
     Walls            Adami walls (sphgrid_walls.*)
     Diffusion        delta-SPH density diffusion (sphgrid_diffusion.*)
     Shifting         particle shifting (sphgrid_shifting.*)
     Transport        the transport velocity (sphgrid_transport.*)
   The pair loops themselves are in sphgrid_loops.cpp; their optional
   terms in sphgrid_terms.h.
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(sphgrid,PairSPHGrid);
// clang-format on
#else

#ifndef LMP_PAIR_SPHGRID_H
#define LMP_PAIR_SPHGRID_H

#include "pair.h"
#include "sphgrid_columns.h"
#include "sphgrid_diffusion.h"
#include "sphgrid_grid.h"
#include "sphgrid_model.h"
#include "sphgrid_shifting.h"
#include "sphgrid_transport.h"
#include "sphgrid_walls.h"
#include "sphgrid_windows.h"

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

 protected:
  enum { NO_VISCOSITY, MORRIS_VISCOSITY };
  enum CommStage {
    COMM_RHO, COMM_WALLSUM, COMM_WALLSTATE, COMM_DRHO, COMM_WALLDIRECTION, COMM_WALLDEPTH,
    COMM_GRADSUM, COMM_GRADIENT, COMM_SHIFTSUM, COMM_SURFACE, COMM_NEARSUM, COMM_TRANSPORTSUM, COMM_WALLSTEPSUM
  };

  // the pair_style keywords: the one place of their defaults
  struct Settings {
    int density = SPHGrid::Model::CONTINUITY;
    int viscosity = MORRIS_VISCOSITY;
    double av_alpha = 0.0, av_beta = 0.0;    // Monaghan artificial viscosity
    double eta = 0.01;                       // viscous regularisation eta / hbar
    int bins = SPHGrid::Grid::PAPER;
    double eps = 0.01;                       // the paper's cell margin
    int prune = SPHGrid::NeighborWindows::PRUNE_AUTO;
    double prune_margin = 0.0;               // prune <distance>
    SPHGrid::Walls::Settings walls;
    SPHGrid::Diffusion::Settings diffusion;
    SPHGrid::Shifting::Settings shifting;
    SPHGrid::Transport::Settings transport;
    bool artificial() const { return av_alpha > 0.0 || av_beta > 0.0; }
  };
  Settings set;

  SPHGrid::Model model;
  SPHGrid::Grid grid;
  SPHGrid::Columns columns;
  SPHGrid::NeighborWindows windows;
  SPHGrid::Walls walls;
  SPHGrid::Diffusion diffusion;
  SPHGrid::Shifting shifting;
  SPHGrid::Transport transport;
  double shift_spacing;    // the mean particle spacing of the shifting's W(dx), at init
  FixSPHGrid *fix;
  CommStage stage;

  // this step's terms (sphgrid_terms.h), and for ONE_MASS the one mass and viscosity
  int terms;
  double one_mass, one_mu;
  bool find_one_mass();

  void allocate();
  void prepare_particles(int nall, bool fresh, bool reallocated);
  void wall_state();
  void check_wall_thickness();
  void diffusion_state();
  // the shifting pass; given: u_s is already in fix sphgrid's shifting state (the
  // transport velocity's), only its velocity and density corrections are made
  void shift(bool given = false);
  void transport_velocity();

  // the passes of the pair loops (sphgrid_loops.cpp)
  void density_summation();
  void density_rate();
  void forces();
  template <class BODY> void for_neighbors(int ii, int i, BODY &&body) const;
  template <bool ONE, bool ANTI, class G> void symmetric_pair_sum(double *out, double scale, bool add, G &&g);
  template <int NS, int ODD, class G> void volume_pair_sum(double *const *S, G &&g);
  template <int DIM, class SHAPE, bool VARH> void eval_density();
  template <int DIM, class SHAPE, int TERMS> void eval_rate();
  template <int DIM, class SHAPE, bool VARH> void eval_density_gradient();
  template <int DIM, class SHAPE, bool VARH> void eval_shifting();
  template <int DIM, class SHAPE, bool VARH> void eval_near_surface();
  void density_gradient();
  void shifting_sums();
  void near_surface();
  template <int DIM, class SHAPE, int TERMS> void eval_forces();
};

}    // namespace LAMMPS_NS

#endif
#endif
