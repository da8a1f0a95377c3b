/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the state checks of fix sphgrid on one atom, a bit per
   failed check, branch-free, so that the fix runs them in the same vector
   loop as its last kick of a step. fix sphgrid's report_state() turns the
   bits into the ERROR that says what went wrong.
     NONFINITE  position, velocity or density not a finite number
     DENSITY    |rho / rho0 - 1| above fix sphgrid densitylimit
     HGROWN     h above the largest h of its type the lists were sized for,
                not > 0, or no longer the one h all particles shared
     INWALL     a fluid particle whose wall colour exceeds Model::WALL_INSIDE
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_CHECKS_H
#define LMP_SPHGRID_CHECKS_H

#include "atom.h"
#include "sphgrid_model.h"

#include <cmath>
#include <vector>

namespace LAMMPS_NS {
namespace SPHGrid {

  // (a plain struct of pointers and numbers, which the loops copy: the
  // members of a struct behind a pointer would be reloaded after each store
  // to a double, which keeps the loop scalar)
  struct StateCheck {
    enum { NONFINITE, DENSITY, HGROWN, INWALL, NCHECK };
    const double *x, *v, *rho, *h;
    const int *mask, *type;
    int groupbit, wallbit;
    // the wall colour of atom i is colour[i] (no walls: null, and no check)
    const double *colour;
    double hmax, density_limit;
    int uniform;
    const double *hmax_t, *rho0inv_t;    // per type, in tables
    // every type has the same h_max and rho0 (those of type 1): check<true>()
    // reads them, not the tables (no gather per atom)
    int one_table;
    double hmax1, rho0inv1;

    StateCheck() = default;
    // tables: storage for the per-type tables, kept by the caller
    StateCheck(const Atom *atom, const double *rho_, const double *h_, int groupbit_, double density_limit_,
               const Model &model, std::vector<double> &tables) :
        x(atom->nlocal ? &atom->x[0][0] : nullptr), v(atom->nlocal ? &atom->v[0][0] : nullptr), rho(rho_),
        h(h_), mask(atom->mask), type(atom->type), groupbit(groupbit_), wallbit(model.wallbit),
        colour(model.wall_colour), hmax(model.h_max),
        density_limit(density_limit_), uniform(model.uniform_h())
    {
      const int ntypes = atom->ntypes;
      tables.assign(2 * (ntypes + 1), 1.0);
      for (int t = 1; t <= ntypes; t++) {
        tables[t] = model.h_max_type[t];
        tables[ntypes + 1 + t] = 1.0 / model.material[t].rho0;
      }
      hmax_t = tables.data();
      rho0inv_t = tables.data() + ntypes + 1;
      hmax1 = hmax_t[1];
      rho0inv1 = rho0inv_t[1];
      one_table = 1;
      for (int t = 2; t <= ntypes; t++) one_table = one_table && hmax_t[t] == hmax1 && rho0inv_t[t] == rho0inv1;
    }

    bool walls() const { return colour != nullptr && wallbit != 0; }
    int operator()(int i) const { return walls() ? check<false, true>(i) : check<false, false>(i); }

    // (branch-free and without calls, so that the loops around it vectorise;
    // ONE: one_table holds; WALLS: walls(), the colour check)
    template <bool ONE, bool WALLS> int check(int i) const
    {
      const double hi = h[i];
      const int t = ONE ? 1 : type[i];
      const double hmax_i = ONE ? hmax1 : hmax_t[t], rho0inv_i = ONE ? rho0inv1 : rho0inv_t[t];
      const int in = (mask[i] & groupbit) != 0;
      const double *xi = x + 3 * i, *vi = v + 3 * i;
      const double s = xi[0] + xi[1] + xi[2] + vi[0] + vi[1] + vi[2] + rho[i];
      const int nonfinite = !(s - s == 0.0);    // (s - s is 0 for a finite s, NaN for inf or NaN)
      const int hgrown = (hi > hmax_i) | !(hi > 0.0) | (uniform & (hi != hmax));
      const int inwall = WALLS ? ((mask[i] & wallbit) == 0) & (colour[i] > Model::WALL_INSIDE) : 0;
      const int density = !nonfinite & (std::fabs(rho[i] * rho0inv_i - 1.0) > density_limit);
      return (hgrown << HGROWN) | ((in & inwall) << INWALL) | ((in & nonfinite) << NONFINITE) |
          ((in & density) << DENSITY);
    }

    // per check: whether an atom of 0 .. n-1 failed it (failed[c]), and the
    // tag of the last one that did (who[c])
    void find(int n, const tagint *tag, int *failed, tagint *who) const
    {
      for (int i = 0; i < n; i++) {
        const int f = (*this)(i);
        for (int c = 0; c < NCHECK; c++)
          if (f & (1 << c)) {
            failed[c] = 1;
            who[c] = tag[i];
          }
      }
    }
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
