/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: neighbour windows and their pruning.

   Windows, built from LAMMPS's half list after each of its builds: the j of
   particle ii's list, sorted, in windows of LANES consecutive indices
   [first, first + LANES), with a bit per lane for the j of the list. With
   sorted atoms the j of one list come in runs of consecutive indices, so a
   window loads as one vector per column where a block of the list would
   gather LANES records. A window with fewer than WINDOW_MIN pairs is not
   kept: its j are gathered in blocks of LANES (the rest), where a window
   would cost more.

   Pruning (the dynamic pruning of GROMACS's buffered pair lists: Pall et
   al., J. Chem. Phys. 153, 134110, 2020): LAMMPS's list holds the pairs
   within the support + skin at its build, for as many steps as no particle
   moves skin/2. Between its builds the pair loops walk only the pairs that
   were within the support + margin at the last prune, pruned again once the
   particles' drift since then (twice the largest displacement, plus kappa
   times the largest change of h) reaches the margin.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_WINDOWS_H
#define LMP_SPHGRID_WINDOWS_H

#include "pointers.h"
#include "sphgrid_columns.h"
#include "sphgrid_model.h"

namespace LAMMPS_NS {
class NeighList;

namespace SPHGrid {

  // the windows of one list
  struct Windows {
    int *start = nullptr;            // windows of list entry ii: start[ii] .. start[ii + 1] - 1
    int *first = nullptr;            // first j of each window
    unsigned char *bits = nullptr;   // lane k holds a pair: bit k
    int *rest_start = nullptr;       // the rest of list entry ii: rest[rest_start[ii] .. rest_start[ii + 1] - 1]
    int *rest = nullptr;
    int start_max = 0, win_max = 0, rest_max = 0;    // allocated lengths
    void reserve(class Memory *, int nstart, int nwin, int nrest);
    void destroy(class Memory *);
  };

  class NeighborWindows : protected Pointers {
   public:
    enum Prune { PRUNE_AUTO, PRUNE_NO, PRUNE_MARGIN };

    NeighborWindows(class LAMMPS *lmp);
    ~NeighborWindows() override;
    // pair_style sphgrid prune auto|no|<margin>
    void set_prune(int mode, double margin);
    // a new run: its lists are new (Neighbor::init() restarts ncalls)
    void begin_run();

    // LAMMPS rebuilt the list since the windows were built
    bool list_changed() const;
    void build(NeighList *);
    // the drift since the last prune is measured with the columns (the
    // positions at the last prune: reference()), while this is true
    bool tracking(bool fresh, int nall) const;
    const double *reference() const { return xprune; }
    bigint reference_len() const { return xprune_len; }
    void set_drift(double drift) { last_drift = drift; }
    // prune afresh where the list is fresh or the drift reached the margin
    void prune_if_needed(bool fresh, bool tracked, NeighList *, const Columns &, const Model &);
    // a step of the run (finish())
    void count_step() { nsteps_run++; }

    // what the pair loops walk: the pruned windows, or the list's
    const Windows &current() const { return *win; }

    // at set-up: how the list fell into windows (the log)
    void statistics(NeighList *);
    // end of a run: how often the windows were pruned (the log)
    void finish();
    double memory_usage() const;

   private:
    Windows listwin;      // the whole list
    Windows prunedwin;    // the pairs of the list within the support + prune_margin
    const Windows *win;   // what the pair loops walk: prunedwin, or listwin without pruning
    bigint win_ncalls;    // neighbor->ncalls of the list the windows were built from
    bigint win_pairs;     // candidates of the list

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

    void prune(double margin, NeighList *, const Columns &, const Model &);
    template <bool VARH> void prune(double margin, NeighList *, const Columns &, const Model &);
  };

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
