/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the generalized wall boundary of Adami, Hu & Adams,
   J. Comput. Phys. 231 (2012) 7057.

   Per wall particle, the sums over its fluid neighbours give its pressure
   (eq. 27), its density from the inverted equation of state (eq. 28) and,
   for no-slip walls, the velocity the viscous term sees (eq. 22-23:
   2 v_w - sum_f v_f W_wf / sum_f W_wf). Per fluid particle the same pass
   sums the wall colour
     c_w = sum_w (m_w / rho0_w) W_fw,
   the wall's volume fraction within its kernel (Shepard): at most 1/2 at a
   flat wall, 3/4 at a right-angled corner in 2d and 7/8 in 3d; above
   Model::WALL_INSIDE the particle lies inside the wall (fix sphgrid checks it).

   At the set-up of a run, check_thickness() checks that each wall holds the
   support of the fluid particles next to it (see sphgrid_walls.cpp).

   pair sphgrid owns the communication: sums() is followed by a reverse
   communication of NSUM values (with newton on), state() by a forward one
   of NSTATE values (pack_sums() ... unpack_state()). Those of every step
   carry only what a particle has: a fluid particle's colour, a wall
   particle's NSUM sums and its state (LAMMPS's Comm sends the count a pack
   returns; a ghost has its owner's mask, so both sides agree on it).
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_WALLS_H
#define LMP_SPHGRID_WALLS_H

#include "pointers.h"
#include "sphgrid_columns.h"
#include "sphgrid_model.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {
class NeighList;

namespace SPHGrid {

  class Walls : protected Pointers {
   public:
    enum Mode { NONE, NOSLIP, FREESLIP };
    // per wall particle: W, p W, rho r W (3), v W (3) (the thickness check
    // uses them for the fluid particles' moments too)
    static constexpr int NSUM = 8;
    // what a ghost wall particle needs: rho, p, the viscous velocity (3)
    static constexpr int NSTATE = 5;

    struct Settings {
      int mode = NONE;
      std::string group;
      double accel[3] = {0.0, 0.0, 0.0};    // the body acceleration g of eq. 27
    };

    Walls(class LAMMPS *lmp);
    ~Walls() override;
    void set(const Settings &s) { settings = s; }
    bool on() const { return settings.mode != NONE; }
    bool freeslip() const { return settings.mode == FREESLIP; }
    int groupbit() const { return bit; }
    // find the wall group; warn about wall particles that fix sphgrid integrates
    void init(int fluid_groupbit);
    bool allocated() const { return sum != nullptr; }
    void grow(int nmax);
    // the colours of the fluid particles, colour[i]
    const double *colours() const;

    // the wall-fluid pairs of the list, in its order, and the wall particles
    // among the owned and ghost ones (after each build of the list and at
    // the set-up of a run; the passes below walk them)
    void find_pairs(NeighList *);
    // the sums of the wall-fluid pairs (before the reverse communication)
    void sums(const Model &, const double *rho, const double *p, const double *h);
    // the wall thickness check (set-up of a run): moments() sums each fluid
    // particle's wall colour and the kernel-weighted offset of its wall
    // neighbours (then a reverse communication of the sums, pack_sums()),
    // directions() makes the offset the unit direction into the wall (then a
    // forward one, pack_direction()), depths() finds the deepest wall
    // neighbour along it (then a reverse one taking the maximum,
    // pack_depth()), thickness_verdict() stops with an ERROR
    void moments(const Model &, const double *h);
    void directions(const Model &);
    void depths(const Model &, const double *h);
    void thickness_verdict(const Model &);
    static constexpr int NDIRECTION = 3, NDEPTH = 4;
    int pack_direction(int n, const int *list, double *buf) const;
    void unpack_direction(int first, int n, const double *buf);
    int pack_depth(int first, int n, double *buf) const;
    void unpack_depth(int n, const int *list, const double *buf);

    // the wall particles' pressure, density and viscous velocity (before the forward communication)
    void state(const Model &, double *rho, double *p);
    // the wall particles' columns from that state
    void columns(Columns &, const Model &, const double *rho, const double *p, bool artificial, bool one_mass);

    // every column of every particle (the thickness check's moments), or
    // with step only what sums() gave a particle: the colour of a fluid
    // particle, the NSUM sums of a wall particle
    int pack_sums(int first, int n, double *buf, bool step) const;
    void unpack_sums(int n, const int *list, const double *buf, bool step);
    // the state of the wall particles only (NSTATE values each)
    int pack_state(int n, const int *list, const double *rho, const double *p, double *buf) const;
    void unpack_state(int first, int n, double *rho, double *p, const double *buf);
    double memory_usage() const;

   private:
    Settings settings;
    int group, bit;
    double **sum;      // NSUM per particle
    double **vwall;    // wall velocity seen by the viscous term
    double *colour;    // per fluid particle: its wall colour c_w
    int nmax;
    // the list's wall-fluid pairs: wall particle pair_wall[q], fluid particle pair_fluid[q]
    std::vector<int> pair_wall, pair_fluid;
    // the wall particles among the owned and ghost ones (find_pairs())
    std::vector<int> wall_index;
    template <class BODY> void wall_fluid_pairs(const double *h, double kappa, BODY &&);
    template <int DIM, class SHAPE> void moment_pairs(const Model &, const double *h);
    template <int DIM, class SHAPE> void depth_pairs(const Model &, const double *h);
    template <int DIM, class SHAPE, bool UNIFORM>
    void sum_pairs(const Model &, const double *rho, const double *p, const double *h);
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
