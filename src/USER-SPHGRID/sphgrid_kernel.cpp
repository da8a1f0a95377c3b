/* ----------------------------------------------------------------------
   USER-SPHGRID: run-time kernel handle (see sphgrid_kernel.h for sources)
------------------------------------------------------------------------- */

#include "sphgrid_kernel.h"

using namespace LAMMPS_NS::SPHGrid;

bool Kernel::parse(const std::string &word, Type &t)
{
  for (int i = 0; i < NTYPES; ++i)
    if (word == name_of(static_cast<Type>(i))) {
      t = static_cast<Type>(i);
      return true;
    }
  return false;
}

const char *Kernel::name_of(Type t)
{
  switch (t) {
    case CUBIC: return CubicSpline::name;
    case QUINTIC: return QuinticSpline::name;
    case WENDLAND_C2: return WendlandC2::name;
    case WENDLAND_C4: return WendlandC4::name;
    default: return "unknown";
  }
}

std::string Kernel::names()
{
  std::string s;
  for (int i = 0; i < NTYPES; ++i) {
    if (i) s += ", ";
    s += name_of(static_cast<Type>(i));
  }
  return s;
}

double Kernel::support() const
{
  double kappa = 0.0;
  dispatch([&](auto, auto shape) { kappa = decltype(shape)::kappa; });
  return kappa;
}

double Kernel::value(double r, double h) const
{
  double w = 0.0;
  dispatch([&](auto dim, auto shape) { w = KernelEval<decltype(dim)::value, decltype(shape)>::w(r, 1.0 / h); });
  return w;
}

double Kernel::gradient_factor(double r, double h) const
{
  double g = 0.0;
  dispatch([&](auto dim, auto shape) {
    g = KernelEval<decltype(dim)::value, decltype(shape)>::gradient_factor(r, 1.0 / h);
  });
  return g;
}
