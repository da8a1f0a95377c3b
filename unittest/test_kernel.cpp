// Unit tests of the one kernel implementation (sphgrid_kernel.h), in 2D and 3D,
// and of the material's equation of state (sphgrid_material.h).
//
// Tolerances: every kernel is a piecewise polynomial in q with breaks at
// integers, so Gauss-Legendre quadrature with 8 nodes per unit interval
// integrates W r^(d-1) exactly (degree <= 15); what is left is round-off,
// ~1e-16 per term over ~50 terms, so 1e-13 is a bound with margin.
// Central differences with step d have truncation error d^2/6 |W'''| and
// round-off ~ 1e-16 |W| / d; with d = 1e-5 h both are below 1e-9 of the
// gradient scale, so 1e-7 of max|dW/dr| leaves a 100x margin.

#include "sphgrid_kernel.h"
#include "sphgrid_material.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace LAMMPS_NS::SPHGrid;

namespace {

const double PI = 3.14159265358979323846;

// 8-point Gauss-Legendre nodes and weights on [-1, 1]
const double GL_X[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                        -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                        0.7966664774136267,  0.9602898564975363};
const double GL_W[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                        0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                        0.2223810344533745, 0.1012285362903763};

struct Case {
  Kernel::Type type;
  int dim;
};

std::vector<Case> all_cases()
{
  std::vector<Case> c;
  for (int t = 0; t < Kernel::NTYPES; ++t)
    for (int d = 2; d <= 3; ++d) c.push_back({static_cast<Kernel::Type>(t), d});
  return c;
}

std::string case_name(const testing::TestParamInfo<Case> &info)
{
  std::string n = Kernel::name_of(info.param.type);
  for (auto &ch : n)
    if (ch == '/') ch = '_';
  return n + "_" + std::to_string(info.param.dim) + "d";
}

// integral of g(r) over [a, b] by 8-point Gauss-Legendre on each unit-h interval
template <class G> double integrate(G g, double a, double b, double step)
{
  double sum = 0.0;
  for (double lo = a; lo < b - 1e-15; lo += step) {
    const double hi = std::min(lo + step, b), mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    for (int k = 0; k < 8; ++k) sum += GL_W[k] * half * g(mid + half * GL_X[k]);
  }
  return sum;
}

class KernelTest : public testing::TestWithParam<Case> {};

}    // namespace

TEST(KernelNames, ParseRoundTrip)
{
  for (int t = 0; t < Kernel::NTYPES; ++t) {
    Kernel::Type parsed;
    ASSERT_TRUE(Kernel::parse(Kernel::name_of(static_cast<Kernel::Type>(t)), parsed));
    EXPECT_EQ(parsed, t);
  }
  Kernel::Type dummy;
  EXPECT_FALSE(Kernel::parse("lucy", dummy));
  EXPECT_FALSE(Kernel::parse("", dummy));
  EXPECT_EQ(Kernel::names(), "cubic, quintic, wendland/c2, wendland/c4");
}

TEST(KernelSupport, Kappa)
{
  EXPECT_EQ(Kernel(Kernel::CUBIC, 3).support(), 2.0);
  EXPECT_EQ(Kernel(Kernel::QUINTIC, 3).support(), 3.0);
  EXPECT_EQ(Kernel(Kernel::WENDLAND_C2, 2).support(), 2.0);
  EXPECT_EQ(Kernel(Kernel::WENDLAND_C4, 2).support(), 2.0);
}

// int W dV = 1: 2 pi int W r dr in 2D, 4 pi int W r^2 dr in 3D
TEST_P(KernelTest, Normalisation)
{
  const Case c = GetParam();
  const Kernel k(c.type, c.dim);
  for (double h : {1.0, 0.37, 2.5e-4}) {
    auto g = [&](double r) {
      return (c.dim == 2 ? 2.0 * PI * r : 4.0 * PI * r * r) * k.value(r, h);
    };
    const double integral = integrate(g, 0.0, k.support() * h, h);
    EXPECT_NEAR(integral, 1.0, 1e-13) << "h = " << h;
  }
}

// W(r, h) = W(r / h, 1) / h^d
TEST_P(KernelTest, Scaling)
{
  const Case c = GetParam();
  const Kernel k(c.type, c.dim);
  const double h = 0.013;
  for (double q = 0.0; q < k.support(); q += 0.0625) {
    const double expect = k.value(q, 1.0) / std::pow(h, c.dim);
    EXPECT_NEAR(k.value(q * h, h), expect, 1e-13 * std::fabs(expect) + 1e-300);
  }
}

// dW/dr = gradient_factor * r, against central differences of value()
TEST_P(KernelTest, GradientMatchesFiniteDifference)
{
  const Case c = GetParam();
  const Kernel k(c.type, c.dim);
  const double h = 0.7, d = 1e-5 * h;
  double scale = 0.0;
  for (double q = 0.01; q < k.support(); q += 0.01)
    scale = std::max(scale, std::fabs(k.gradient_factor(q * h, h) * q * h));
  for (double q = 0.013; q < k.support() - 1e-3; q += 0.0173) {
    const double r = q * h;
    const double fd = (k.value(r + d, h) - k.value(r - d, h)) / (2.0 * d);
    EXPECT_NEAR(k.gradient_factor(r, h) * r, fd, 1e-7 * scale) << "q = " << q;
  }
}

// W and grad W vanish at and beyond the support, W > 0 and dW/dr < 0 inside
TEST_P(KernelTest, CompactSupportAndMonotone)
{
  const Case c = GetParam();
  const Kernel k(c.type, c.dim);
  const double h = 1.3, edge = k.support() * h;
  for (double r : {edge, edge * (1 + 1e-12), edge * 1.5, edge * 10})
  {
    EXPECT_EQ(k.value(r, h), 0.0);
    EXPECT_EQ(k.gradient_factor(r, h), 0.0);
  }
  double prev = k.value(0.0, h);
  EXPECT_GT(prev, 0.0);
  for (double q = 0.01; q < k.support() - 1e-9; q += 0.01) {
    const double w = k.value(q * h, h);
    EXPECT_GT(w, 0.0) << "q = " << q;
    EXPECT_LT(w, prev) << "q = " << q;
    EXPECT_LT(k.gradient_factor(q * h, h), 0.0) << "q = " << q;
    prev = w;
  }
  // f'(q)/q is bounded at q = 0 (no division by r in the pair loop)
  EXPECT_TRUE(std::isfinite(k.gradient_factor(0.0, h)));
  EXPECT_TRUE(std::isfinite(k.gradient_factor(1e-12, h)));
}

// the pair kernel W(r_ij, (h_i + h_j) / 2) is symmetric in i and j, and
// grad_i W_ij = -grad_j W_ji, with support exactly h_i + h_j for kappa = 2
TEST_P(KernelTest, PairSymmetry)
{
  const Case c = GetParam();
  const Kernel k(c.type, c.dim);
  const double hi = 0.8, hj = 2.9, hbar = 0.5 * (hi + hj);
  const double xi[3] = {0.1, -0.4, 0.25}, xj[3] = {0.9, 0.3, -0.6};
  double r = 0.0;
  for (int a = 0; a < 3; ++a) r += (xi[a] - xj[a]) * (xi[a] - xj[a]);
  r = std::sqrt(r);
  const double hbar_ji = 0.5 * (hj + hi);
  EXPECT_EQ(k.value(r, hbar), k.value(r, hbar_ji));
  const double fij = k.gradient_factor(r, hbar), fji = k.gradient_factor(r, hbar_ji);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(fij * (xi[a] - xj[a]), -fji * (xj[a] - xi[a]));
  if (k.support() == 2.0) {
    EXPECT_GT(k.value((hi + hj) * (1 - 1e-9), hbar), 0.0);
    // q = (h_i + h_j) / hbar rounds to 2 within a few ulp, so W there is
    // at most (1e-15)^3 of W(0); the pair loop's r < kappa hbar test excludes it
    EXPECT_LE(k.value(hi + hj, hbar), 1e-30 * k.value(0.0, hbar));
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernels, KernelTest, testing::ValuesIn(all_cases()), case_name);

// ---------------------------------------------------------------------------
// Material: the Tait pressure's whole-number power by repeated squaring equals
// pow to round-off: at most ceil(log2 gamma) + popcount(gamma) - 1 <= 7
// roundings of eps/2 each for gamma <= 16, so 8 eps relative.

TEST(Material, WholeGammaPowerEqualsPow)
{
  const double eps = std::numeric_limits<double>::epsilon();
  for (int g = 1; g <= 16; g++) {
    Material m;
    m.eos = Material::TAIT;
    m.rho0 = 1000.0;
    m.c0 = 10.0;
    m.gamma = g;
    m.finish();
    ASSERT_EQ(m.igamma, g);
    for (double x = 0.5; x <= 1.5; x += 0.0137)
      EXPECT_NEAR(m.gamma_power(x), std::pow(x, g), 8 * eps * std::pow(x, g)) << "gamma " << g << " x " << x;
  }
  Material m;
  m.eos = Material::TAIT;
  m.rho0 = 1000.0;
  m.c0 = 10.0;
  m.gamma = 7.5;    // not a whole number: pow
  m.finish();
  EXPECT_EQ(m.igamma, 0);
  EXPECT_EQ(m.gamma_power(1.1), std::pow(1.1, 7.5));
  EXPECT_DOUBLE_EQ(m.pressure(1000.0), 0.0);
}
