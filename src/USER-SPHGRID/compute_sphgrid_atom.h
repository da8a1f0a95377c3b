/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: compute sphgrid/atom, per-particle SPH quantities
------------------------------------------------------------------------- */

#ifdef COMPUTE_CLASS
// clang-format off
ComputeStyle(sphgrid/atom,ComputeSPHGridAtom);
// clang-format on
#else

#ifndef LMP_COMPUTE_SPHGRID_ATOM_H
#define LMP_COMPUTE_SPHGRID_ATOM_H

#include "compute.h"

#include <vector>

namespace LAMMPS_NS {
namespace SPHGrid {
  struct Model;
}

class ComputeSPHGridAtom : public Compute {
 public:
  ComputeSPHGridAtom(class LAMMPS *, int, char **);
  ~ComputeSPHGridAtom() override;
  void init() override;
  void compute_peratom() override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

 private:
  enum Value { RHO, DRHO, PRESSURE, H, NEIGHBORS, WSUM };
  std::vector<int> values;
  bool need_pairs;
  int nmax;
  double *vec;
  double **arr;
  double **pairsum;    // per local and ghost atom: neighbours, kernel sum
  class Pair *pair;
  const SPHGrid::Model *model;    // pair sphgrid's (Pair::extract)
  class FixSPHGrid *fix;

  void sum_pairs();
};

}    // namespace LAMMPS_NS

#endif
#endif
