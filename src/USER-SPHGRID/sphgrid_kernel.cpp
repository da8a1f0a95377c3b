/* ----------------------------------------------------------------------
   USER-SPHGRID: run-time kernel handle (see sphgrid_kernel.h for sources)
------------------------------------------------------------------------- */

#include "sphgrid_kernel.h"

using namespace LAMMPS_NS::SPHGrid;

namespace {
struct ValueFn {
  double r, h, result;
  template <int DIM, class S> void operator()() { result = KernelEval<DIM, S>::w(r, 1.0 / h); }
};
struct GradFn {
  double r, h, result;
  template <int DIM, class S> void operator()()
  {
    result = KernelEval<DIM, S>::gradient_factor(r, 1.0 / h);
  }
};
struct SupportFn {
  double result;
  template <int DIM, class S> void operator()() { result = S::kappa; }
};
}    // namespace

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
  SupportFn fn{0.0};
  dispatch(fn);
  return fn.result;
}

double Kernel::value(double r, double h) const
{
  ValueFn fn{r, h, 0.0};
  dispatch(fn);
  return fn.result;
}

double Kernel::gradient_factor(double r, double h) const
{
  GradFn fn{r, h, 0.0};
  dispatch(fn);
  return fn.result;
}
