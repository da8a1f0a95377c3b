/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the model, what every style of the package needs to know
   of the SPH discretisation: the kernel, the materials, how density is
   found, the smoothing lengths the neighbour lists were sized for, and the
   wall group with its colours.

   pair sphgrid owns it (pair_style and pair_coeff set it, its init_style
   finds the h statistics); fix sphgrid and compute sphgrid/atom read it
   through Pair::extract(MODEL_EXTRACT), so that they need no pair header:
   the dependency runs one way, from the pair to the fix's state.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_MODEL_H
#define LMP_SPHGRID_MODEL_H

#include "sphgrid_kernel.h"
#include "sphgrid_material.h"

#include <vector>

namespace LAMMPS_NS {
namespace SPHGrid {

  // the name under which pair sphgrid's extract() gives its Model
  static constexpr const char *MODEL_EXTRACT = "sphgrid/model";

  struct Model {
    enum Density { CONTINUITY, SUMMATION };

    Kernel kernel;
    int density = CONTINUITY;
    std::vector<Material> material;    // per type 1 .. ntypes (0 unused)

    // the smoothing lengths over all ranks at the last init (Grid::h_statistics())
    double h_max = 0.0;    // sizes the ghost cut-off and the paper's cell
    double h_min = 0.0;    // equal to h_max: the uniform-h pair loops
    double h_mean = 0.0;
    std::vector<double> h_max_type;     // per type: largest h (sizes its pair cut-offs)
    std::vector<double> h_mean_type;    // per type: mean h

    // the wall group (0: no walls) and, per fluid particle, its wall colour
    // at the last force evaluation, wall_colour[i]
    // (Walls: the wall's volume fraction within the particle's kernel)
    int wallbit = 0;
    const double *wall_colour = nullptr;
    // a fluid particle whose wall colour exceeds this lies inside the wall,
    // beyond the 7/8 of a 3d corner plus the few per cent of a lattice's kernel sum
    static constexpr double WALL_INSIDE = 0.9;

    bool continuity() const { return density == CONTINUITY; }
    bool uniform_h() const { return h_min == h_max; }
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
