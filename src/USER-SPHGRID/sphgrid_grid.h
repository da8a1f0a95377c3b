/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the paper's grid on LAMMPS's bins. The smoothing-length
   statistics over all ranks (h_max sizes the ghost cut-off and the cell),
   the bin size of the grid of Afanasiev, Makarchuk & Popov (cells of side
   kappa h_max (1 + eps), own and adjacent cells searched), the check that
   the support fits LAMMPS's neighbour lists in this box, and the
   warning when a spread of h makes the search degrade toward brute force.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_GRID_H
#define LMP_SPHGRID_GRID_H

#include "pointers.h"
#include "sphgrid_model.h"

#include <string>

namespace LAMMPS_NS {
namespace SPHGrid {

  class Grid : protected Pointers {
   public:
    enum Bins { PAPER, LAMMPS_DEFAULT };
    Grid(class LAMMPS *lmp) : Pointers(lmp), binsize_set(0.0) {}
    ~Grid() override;
    // h over all ranks into the model's h statistics
    void h_statistics(Model &, const double *h);
    // ERROR where the support kappa h_max holds more particles than LAMMPS's lists can
    void check_box(const Model &);
    // set LAMMPS's bins for the grid; the line the log gets about it
    std::string set_bins(const Model &, int bins, double eps);
    // the warning of a search that scans many more candidates than needed
    void warn_search_cost(const Model &);

   private:
    double binsize_set;    // the bin size this grid last gave neighbor (0: none)
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
