/* ----------------------------------------------------------------------
   USER-SPHGRID: the pair loops of pair sphgrid and their dispatch.

   The only file with the vectorised pair loops: every pass over the pairs
   (summation density, continuity rate, forces) walks the neighbour windows
   through for_neighbors(), whose two inner loops carry the marker that
   unittest/check_vectorised.py checks (at the loop lines only). Each pass
   is one template per dimension, kernel shape and set of terms
   (sphgrid_terms.h), dispatched through Kernel::dispatch() and
   dispatch_bits(). Sources of the equations: pair_sphgrid.cpp's header.
------------------------------------------------------------------------- */

#include "pair_sphgrid.h"

#include "atom.h"
#include "comm.h"
#include "fix_sphgrid.h"
#include "force.h"
#include "neigh_list.h"
#include "sphgrid_simd.h"
#include "sphgrid_terms.h"

#include <cmath>
#include <type_traits>

using namespace LAMMPS_NS;
using namespace SPHGrid;

/* ----------------------------------------------------------------------
   The j of one i's neighbour list (build_windows()): body(k, j, valid) for
   lane k, first over the windows, j = first + k, then over the j of the
   sparse windows in blocks of LANES, j = rest[...]. valid is false for a
   lane without a pair of the list (which gets j = i in a block past the
   rest's end), and such a lane must add nothing. The LANES j of a window are
   consecutive, so a column loads as one vector and a sum column updates as
   one; a block gathers. Per-lane sums acc[k] stay in registers to the
   list's end; no scalar remainder loop runs.
------------------------------------------------------------------------- */

template <class BODY> SPHGRID_INLINE inline void PairSPHGrid::for_neighbors(int ii, int i, BODY &&body) const
{
  // (locals, not members: a member read in the loop becomes a masked load of
  // a pointer, which keeps GCC from vectorising it)
  const Windows &w = windows.current();
  const int *const first = w.first, *const rest = w.rest;
  const unsigned char *const bits = w.bits;
  const int e1 = w.start[ii + 1];
  for (int e = w.start[ii]; e < e1; e++) {
    const int j0 = first[e];
    // (the lane test in 64 bits: a 32-bit value in the loop makes GCC pick
    // vectors of 4 ints, i.e. 16 bytes, and run the doubles in pairs)
    const long long b = bits[e];
#pragma omp simd simdlen(SPHGRID_LANES)
    for (int k = 0; k < LANES; k++) {    // SPHGRID_VECTOR_LOOP: unittest/check_vectorised.py
      body(k, j0 + k, (b & LANE_BIT64[k]) != 0);
    }
  }
  // a short rest costs less pair by pair than as a gathered block
  const int r0 = w.rest_start[ii], r1 = w.rest_start[ii + 1];
  if (r1 - r0 <= SCALAR_REST_MAX) {
    for (int q = r0; q < r1; q++) body(0, rest[q], true);
    return;
  }
  // (its j-sums are scatter stores, which only AVX-512 has: for AVX2 GCC
  // leaves this loop scalar)
  for (int q0 = r0; q0 < r1; q0 += LANES) {
#pragma omp simd simdlen(SPHGRID_LANES)
    for (int k = 0; k < LANES; k++) {    // SPHGRID_VECTOR_LOOP(scatter): unittest/check_vectorised.py
      const bool valid = q0 + k < r1;
      body(k, valid ? rest[q0 + k] : i, valid);
    }
  }
}

/* ----------------------------------------------------------------------
   summation density rho_i = sum_j m_j W(r_ij, hbar), self term included
------------------------------------------------------------------------- */

void PairSPHGrid::density_summation()
{
  model.kernel.dispatch([&](auto dim, auto shape) {
    constexpr int DIM = decltype(dim)::value;
    if (!model.uniform_h()) eval_density<DIM, decltype(shape), true>();
    else eval_density<DIM, decltype(shape), false>();
  });
  if (force->newton_pair) {
    stage = COMM_RHO;
    comm->reverse_comm(this, 1);
  }
}

/* ----------------------------------------------------------------------
   continuity: drho_i/dt = sum_j m_j v_ij . grad_i W_ij (Monaghan 1992,
   eq. 2.12) with v = v^{n+1/2} and the kernel at the step's midpoint
   x^{n+1/2} = x^{n+1} - dt/2 v^{n+1/2}, so that rho^{n+1} = rho^n + dt drho/dt
   is the midpoint rule (second order). Leapfrog with the velocity kicks, it
   keeps sound waves at constant amplitude for omega dt < 2; the same rate
   from the previous step's velocities, in the force pass, grows every mode
   by sqrt(1 + (omega dt)^2) per step.
------------------------------------------------------------------------- */

void PairSPHGrid::density_rate()
{
  model.kernel.dispatch([&](auto dim, auto shape) {
    dispatch_bits<NRATE_TERMS>(terms & RATE_TERMS, [&](auto bits) {
      eval_rate<decltype(dim)::value, decltype(shape), decltype(bits)::value & RATE_TERMS>();
    });
  });
  if (force->newton_pair) {
    stage = COMM_DRHO;
    comm->reverse_comm(this, 1);
  }
}

/* ----------------------------------------------------------------------
   A sum over the pairs of the half list that is symmetric in i and j:
     out_i += sum_j m_j g(i, j),  out_j += m_i g(i, j)  (g(i, j) = g(j, i))
   (with add false, out is set to the sum, not added to)
   the form of the summation density (g = W_ij) and of the continuity rate
   (g = v_ij . grad_i W_ij); g(pi, pj, valid) is 0 where valid is false.
   With ANTI, g gives a pair {s, a} whose a is antisymmetric and weighted by
   the volume, out_i += V_j a, out_j -= V_i a (density diffusion; V the
   volume column, 1 / rho with ONE).
   A constant factor of every g (the kernel's factor of h, for one h) is
   left out of g and multiplies the sums instead: out_j += scale * sum.
   With newton off, a ghost j's share is left to its owner.
------------------------------------------------------------------------- */

namespace {
struct SymAnti {
  double s, a;
};

// f(integral_constant<int, 0>) ... f(integral_constant<int, N - 1>): a loop
// over the components of a pair term written out, so that no loop is left
// inside the vector loop
template <class F, int... Q> SPHGRID_INLINE inline void unrolled_impl(F &f, std::integer_sequence<int, Q...>)
{
  (f(std::integral_constant<int, Q>{}), ...);
}
template <int N, class F> SPHGRID_INLINE inline void unrolled(F &&f)
{
  unrolled_impl(f, std::make_integer_sequence<int, N>{});
}

// the pair's share of B = sum_j (x_j - x_i) (x) grad_i W_ij V_j, its upper
// triangle (2d xx xy yy, 3d xx xy xz yy yz zz): nF d (x) d with nF = -F,
// into c[0 ..]; returns the number of components written
template <int DIM>
SPHGRID_INLINE inline int renormalisation_terms(double *c, double nF, double dx, double dy, double dz)
{
  if constexpr (DIM == 3) {
    c[0] = nF * dx * dx;
    c[1] = nF * dx * dy;
    c[2] = nF * dx * dz;
    c[3] = nF * dy * dy;
    c[4] = nF * dy * dz;
    c[5] = nF * dz * dz;
    return 6;
  } else {
    c[0] = nF * dx * dx;
    c[1] = nF * dx * dy;
    c[2] = nF * dy * dy;
    return 3;
  }
}

// f d into c[0 .. DIM - 1]
template <int DIM> SPHGRID_INLINE inline void vector_terms(double *c, double f, double dx, double dy, double dz)
{
  c[0] = f * dx;
  c[1] = f * dy;
  if constexpr (DIM == 3) c[2] = f * dz;
}
}    // namespace

template <bool ONE, bool ANTI, class G>
void PairSPHGrid::symmetric_pair_sum(double *out, double scale, bool add, G &&g_in)
{
  // a local copy, whose captures the stores to S below cannot alias
  const typename std::decay<G>::type g = g_in;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const double *const M = columns.col[Columns::CM], *const V = columns.col[Columns::CVOL];
  double *const S = columns.col[Columns::CSUM0];    // zero here, and left zero
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Columns::Particle pi = columns.particle(i);
    double acc[LANES] = {};
    for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
      // every lane computes; g is 0 for a lane without a pair
      // (ONE: the one mass multiplies the sums, not each pair)
      // the j of one window are distinct
      if constexpr (ANTI) {
        const SymAnti t = g(pi, j, valid);
        acc[k] += (ONE ? t.s : M[j] * t.s) + V[j] * t.a;
        S[j] += (ONE ? t.s : pi.m * t.s) - pi.vol * t.a;
      } else {
        const double gij = g(pi, j, valid);
        acc[k] += ONE ? gij : M[j] * gij;
        S[j] += ONE ? gij : pi.m * gij;
      }
    });
    S[i] += lane_sum(acc);
  }
  // with newton off, a ghost j's share is left to its owner (its out is 0)
  const int nout = force->newton_pair ? nall : nlocal;
  if (ONE) scale *= one_mass;
  for (int j = 0; j < nout; j++) {
    out[j] = (add ? out[j] : 0.0) + scale * S[j];
    S[j] = 0.0;
  }
  for (int j = nout; j < nall; j++) {
    if (!add) out[j] = 0.0;
    S[j] = 0.0;
  }
  for (int j = nall; j < nall + LANES; j++) S[j] = 0.0;
}

/* ----------------------------------------------------------------------
   A sum of NS components over the pairs of the half list, weighted by the
   volume V = m / rho of the other particle:
     S_q[i] += sum_j V_j c_q(i, j),  S_q[j] += (+-) V_i c_q(i, j)
   with - for the components of bit q of ODD (those odd in x_i - x_j, such as
   grad_i W_ij), + for the others; g(pi, j, valid, c) writes c, 0 where
   valid is false. With newton, the ghosts' sums are their owners' shares.
------------------------------------------------------------------------- */

template <int NS, int ODD, class G> void PairSPHGrid::volume_pair_sum(double *const *S_in, G &&g_in)
{
  const typename std::decay<G>::type g = g_in;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const double *const V = columns.col[Columns::CVOL];
  double *S[NS];
  for (int q = 0; q < NS; q++) S[q] = S_in[q];
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Columns::Particle pi = columns.particle(i);
    double acc[NS][LANES] = {};
    for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
      double c[NS];
      g(pi, j, valid, c);
      const double vj = V[j], vi = pi.vol;
      unrolled<NS>([&](auto q) SPHGRID_INLINE {
        constexpr int Q = decltype(q)::value;
        acc[Q][k] += vj * c[Q];
        if constexpr ((ODD >> Q) & 1) S[Q][j] -= vi * c[Q];
        else S[Q][j] += vi * c[Q];
      });
    });
    for (int q = 0; q < NS; q++) S[q][i] += lane_sum(acc[q]);
  }
}

template <int DIM, class SHAPE, int TERMS> void PairSPHGrid::eval_rate()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr bool WALLS = TERMS & WALL;
  constexpr bool VARH = TERMS & VARIABLE_H;
  constexpr bool DIFF = TERMS & DIFFUSION;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / model.h_max, suppsq_u = kappa * model.h_max * kappa * model.h_max;

  // the midpoint positions x - dt/2 v (prepare_particles())
  const double *const X = columns.col[Columns::CXM], *const Y = columns.col[Columns::CYM], *const Z = columns.col[Columns::CZM];
  const double *const VX = columns.col[Columns::CVX], *const VY = columns.col[Columns::CVY], *const VZ = columns.col[Columns::CVZ];
  const double *const H = columns.col[Columns::CH], *const WL = columns.col[Columns::CWALL];
  // density diffusion (sphgrid_diffusion.h): rho^n, its gradient G
  const double *const R = columns.col[Columns::CRHO];
  const double *const GX = columns.col[Columns::CGX], *const GY = columns.col[Columns::CGY], *const GZ = columns.col[Columns::CGZ];
  const double dcoef = DIFF ? diffusion.coefficient(model) : 0.0, dcoef_h_u = dcoef * model.h_max;

  // v_ij . grad_i W_ij at the midpoint x_ij - dt/2 v_ij (in 2d without z);
  // for one h the kernel's factor of h multiplies the sums, not each pair
  const double scale = VARH ? 1.0 : KE::gradient_scale(hinv_u);
  symmetric_pair_sum<bool(TERMS & ONE_MASS), DIFF>(fix->drho(), scale, false, [=](const Columns::Particle &pi, int j, bool valid) SPHGRID_INLINE {
    const double vx = pi.v[0] - VX[j], vy = pi.v[1] - VY[j];
    const double vz = DIM == 3 ? pi.vz - VZ[j] : 0.0;
    const double dx = pi.xm[0] - X[j], dy = pi.xm[1] - Y[j];
    const double dz = DIM == 3 ? pi.zm - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    double hinv, suppsq, hbar = 0.0;
    if (VARH) {
      hbar = 0.5 * (pi.h + H[j]);
      hinv = 1.0 / hbar;
      suppsq = kappa * kappa * hbar * hbar;
    } else {
      hinv = hinv_u;
      suppsq = suppsq_u;
    }
    bool inside = valid & (rsq < suppsq);
    if (WALLS) inside = inside & !((pi.wall != 0.0) & (WL[j] != 0.0));
    const double F = inside ? (VARH ? KE::gradient_scale(hinv) : 1.0) * SHAPE::dfq_r(sqrt(rsq), hinv) : 0.0;
    const double rate = (DIM == 3 ? vx * dx + vy * dy + vz * dz : vx * dx + vy * dy) * F;
    if constexpr (DIFF) {
      // -2 delta c0 hbar [(rho_j - rho_i) + (G_i + G_j)/2 . (x_i - x_j)] F:
      // fluid-fluid pairs only
      const bool fluid = WALLS ? !((pi.wall != 0.0) | (WL[j] != 0.0)) : true;
      const double corr = 0.5 * ((pi.g[0] + GX[j]) * dx + (pi.g[1] + GY[j]) * dy + (DIM == 3 ? (pi.g[2] + GZ[j]) * dz : 0.0));
      const double a = -(VARH ? dcoef * hbar : dcoef_h_u) * ((R[j] - pi.rho) + corr) * F;
      return SymAnti{rate, fluid ? a : 0.0};
    } else
      return rate;
  });
}

/* ----------------------------------------------------------------------
   Antuono's renormalised density gradient (sphgrid_diffusion.h): the sums
   of L_i^-1 = sum_j (x_j - x_i) (x) grad_i W_ij V_j (its upper triangle) and
   of sum_j (rho_j - rho_i) grad_i W_ij V_j, over the fluid-fluid pairs at
   the continuity rate's midpoint positions, from rho^n. Both are even in
   x_i - x_j: j gets the same terms weighted by V_i.
------------------------------------------------------------------------- */

template <int DIM, class SHAPE, bool VARH> void PairSPHGrid::eval_density_gradient()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr int NS = DIM == 3 ? 9 : 5;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / model.h_max, suppsq_u = kappa * model.h_max * kappa * model.h_max;
  const double gscale_u = KE::gradient_scale(hinv_u);
  const double *const X = columns.col[Columns::CXM], *const Y = columns.col[Columns::CYM], *const Z = columns.col[Columns::CZM];
  const double *const H = columns.col[Columns::CH], *const WL = columns.col[Columns::CWALL];
  const double *const R = columns.col[Columns::CRHO];
  volume_pair_sum<NS, 0>(diffusion.sums.col(), [=](const Columns::Particle &pi, int j, bool valid, double *c) SPHGRID_INLINE {
    const double dx = pi.xm[0] - X[j], dy = pi.xm[1] - Y[j];
    const double dz = DIM == 3 ? pi.zm - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    double hinv, suppsq, gscale;
    if (VARH) {
      const double hbar = 0.5 * (pi.h + H[j]);
      hinv = 1.0 / hbar;
      suppsq = kappa * kappa * hbar * hbar;
      gscale = KE::gradient_scale(hinv);
    } else {
      hinv = hinv_u;
      suppsq = suppsq_u;
      gscale = gscale_u;
    }
    // (the wall column is zero without walls)
    const bool inside = valid & (rsq < suppsq) & !((pi.wall != 0.0) | (WL[j] != 0.0));
    const double F = inside ? gscale * SHAPE::dfq_r(sqrt(rsq), hinv) : 0.0;
    const int nb = renormalisation_terms<DIM>(c, -F, dx, dy, dz);
    vector_terms<DIM>(c + nb, (R[j] - pi.rho) * F, dx, dy, dz);
  });
}

/* ----------------------------------------------------------------------
   the sums of particle shifting (sphgrid_shifting.h) at x^n: B (its upper
   triangle, even in x_i - x_j), C = sum_j grad_i W_ij V_j and
   s = sum_j [1 + R (W_ij / W(dx))^4] grad_i W_ij V_j (both odd), the
   velocity gradient's sum_j (v_j - v_i) (x) grad_i W_ij V_j (even), the
   wall particles' part of C (odd) and the density gradient's
   sum_j (rho_j - rho_i) grad_i W_ij V_j (even), over every pair but
   wall-wall ones
------------------------------------------------------------------------- */

template <int DIM, class SHAPE, bool VARH> void PairSPHGrid::eval_shifting()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr int NS = DIM == 3 ? 27 : 15;
  // odd in x_i - x_j: C, s and C_w
  constexpr int ODD = DIM == 3 ? 0xE00FC0 : 0x1878;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / model.h_max, suppsq_u = kappa * model.h_max * kappa * model.h_max;
  const double gscale_u = KE::gradient_scale(hinv_u);
  // W(dx) for one h; for h per pair W(q0 hbar, hbar), q0 = dx / mean h
  const double wdx_inv_u = 1.0 / KE::w(shift_spacing, hinv_u), q0 = shift_spacing / model.h_mean;
  const double R = Shifting::R;
  const double *const X = columns.col[Columns::CX], *const Y = columns.col[Columns::CY], *const Z = columns.col[Columns::CZ];
  const double *const H = columns.col[Columns::CH], *const WL = columns.col[Columns::CWALL];
  const double *const VX = columns.col[Columns::CVX], *const VY = columns.col[Columns::CVY], *const VZ = columns.col[Columns::CVZ];
  const double *const RH = columns.col[Columns::CRHO];
  volume_pair_sum<NS, ODD>(shifting.sums.col(), [=](const Columns::Particle &pi, int j, bool valid, double *c) SPHGRID_INLINE {
    const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
    const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    double hinv, suppsq, gscale, wdx_inv;
    if (VARH) {
      const double hbar = 0.5 * (pi.h + H[j]);
      hinv = 1.0 / hbar;
      suppsq = kappa * kappa * hbar * hbar;
      gscale = KE::gradient_scale(hinv);
      wdx_inv = 1.0 / KE::w_inside(q0 * hbar, hinv);
    } else {
      hinv = hinv_u;
      suppsq = suppsq_u;
      gscale = gscale_u;
      wdx_inv = wdx_inv_u;
    }
    // walls do not act on walls (the wall column is zero without walls)
    const bool inside = valid & (rsq < suppsq) & !((pi.wall != 0.0) & (WL[j] != 0.0));
    const double r = sqrt(rsq);
    const double F = inside ? gscale * SHAPE::dfq_r(r, hinv) : 0.0;
    const double w = KE::w_inside(r, hinv) * wdx_inv, w2 = w * w;
    const double Fs = F * (1.0 + R * (w2 * w2));
    // B, C, s, then (v_j - v_i)_a grad_b W (even in x_i - x_j), then C_w:
    // the pair counts where one of the two is a wall particle
    const int nb = renormalisation_terms<DIM>(c, -F, dx, dy, dz);
    vector_terms<DIM>(c + nb, F, dx, dy, dz);
    vector_terms<DIM>(c + nb + DIM, Fs, dx, dy, dz);
    vector_terms<DIM>(c + nb + 2 * DIM, (VX[j] - pi.v[0]) * F, dx, dy, dz);
    vector_terms<DIM>(c + nb + 3 * DIM, (VY[j] - pi.v[1]) * F, dx, dy, dz);
    if constexpr (DIM == 3) vector_terms<DIM>(c + nb + 4 * DIM, (VZ[j] - pi.vz) * F, dx, dy, dz);
    vector_terms<DIM>(c + nb + 2 * DIM + DIM * DIM, F * (pi.wall + WL[j]), dx, dy, dz);
    // (rho_j - rho_i) grad_i W (even)
    vector_terms<DIM>(c + nb + 3 * DIM + DIM * DIM, (RH[j] - pi.rho) * F, dx, dy, dz);
  });
}

/* ----------------------------------------------------------------------
   the near-surface count of particle shifting: sum_j V_j (f_i + f_j) over
   the pairs within the support (f the surface flag), > 0 where i or a
   neighbour is a surface particle
------------------------------------------------------------------------- */

template <int DIM, class SHAPE, bool VARH> void PairSPHGrid::eval_near_surface()
{
  const double kappa = SHAPE::kappa;
  const double suppsq_u = kappa * model.h_max * kappa * model.h_max;
  const double *const X = columns.col[Columns::CX], *const Y = columns.col[Columns::CY], *const Z = columns.col[Columns::CZ];
  const double *const H = columns.col[Columns::CH], *const FS = columns.col[Columns::CSURFACE];
  volume_pair_sum<1, 0>(shifting.sums.col() + Shifting::near_column(DIM), [=](const Columns::Particle &pi, int j, bool valid, double *c) SPHGRID_INLINE {
    const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
    const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    const double hbar = VARH ? 0.5 * (pi.h + H[j]) : 0.0;
    const bool inside = rsq < (VARH ? kappa * kappa * hbar * hbar : suppsq_u);
    const double f = pi.surface + FS[j];
    const double w = inside ? f : 0.0;
    // (valid folded into inside leaves the gathered blocks scalar, as in
    // eval_density)
    c[0] = valid ? w : 0.0;
  });
}

void PairSPHGrid::near_surface()
{
  model.kernel.dispatch([&](auto dim, auto shape) {
    constexpr int DIM = decltype(dim)::value;
    if (!model.uniform_h()) eval_near_surface<DIM, decltype(shape), true>();
    else eval_near_surface<DIM, decltype(shape), false>();
  });
}

void PairSPHGrid::density_gradient()
{
  model.kernel.dispatch([&](auto dim, auto shape) {
    constexpr int DIM = decltype(dim)::value;
    if (!model.uniform_h()) eval_density_gradient<DIM, decltype(shape), true>();
    else eval_density_gradient<DIM, decltype(shape), false>();
  });
}

void PairSPHGrid::shifting_sums()
{
  model.kernel.dispatch([&](auto dim, auto shape) {
    constexpr int DIM = decltype(dim)::value;
    if (!model.uniform_h()) eval_shifting<DIM, decltype(shape), true>();
    else eval_shifting<DIM, decltype(shape), false>();
  });
}

template <int DIM, class SHAPE, bool VARH> void PairSPHGrid::eval_density()
{
  using KE = KernelEval<DIM, SHAPE>;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / model.h_max, suppsq_u = kappa * model.h_max * kappa * model.h_max;
  double *const rho = fix->rho();
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const double *const X = columns.col[Columns::CX], *const Y = columns.col[Columns::CY], *const Z = columns.col[Columns::CZ];
  const double *const M = columns.col[Columns::CM], *const H = columns.col[Columns::CH];

  for (int i = 0; i < nall; i++) rho[i] = 0.0;
  for (int i = 0; i < nlocal; i++) rho[i] = M[i] * KE::w(0.0, 1.0 / H[i]);

  symmetric_pair_sum<false, false>(rho, 1.0, true, [=](const Columns::Particle &pi, int j, bool valid) SPHGRID_INLINE {
    const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
    const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    const double hbar = 0.5 * (pi.h + H[j]);
    const double hinv = VARH ? 1.0 / hbar : hinv_u;
    const bool inside = rsq < (VARH ? kappa * kappa * hbar * hbar : suppsq_u);
    const double W = inside ? KE::w_inside(sqrt(rsq), hinv) : 0.0;
    return valid ? W : 0.0;    // (valid folded into inside leaves 4 variants scalar)
  });
}

void PairSPHGrid::forces()
{
  model.kernel.dispatch([&](auto dim, auto shape) {
    dispatch_bits<NFORCE_TERMS>(force_index(terms & FORCE_TERMS), [&](auto bits) {
      eval_forces<decltype(dim)::value, decltype(shape), force_terms(decltype(bits)::value)>();
    });
  });
}

template <int DIM, class SHAPE, int TERMS> void PairSPHGrid::eval_forces()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr bool VISC = TERMS & VISCOSITY;
  constexpr bool AV = TERMS & ARTIFICIAL;
  constexpr bool WALLS = TERMS & WALL;
  constexpr bool VARH = TERMS & VARIABLE_H;
  // one mass m and viscosity mu for all: m_j = m leaves every pair term, and
  // m_j (mu_i + mu_j) / (rho_i rho_j) = m 2 mu / (rho_i rho_j)
  constexpr bool ONE = TERMS & ONE_MASS;
  // the transport velocity's background-pressure sums (sphgrid_transport.h)
  constexpr bool TRANS = TERMS & TRANSPORT;
  const double kappa = SHAPE::kappa;

  double *const f0 = &atom->f[0][0];
  double *const *const tsum = transport.sums.col();
  double *const TX = TRANS ? tsum[0] : nullptr, *const TY = TRANS ? tsum[1] : nullptr;
  double *const TZ = TRANS && DIM == 3 ? tsum[2] : nullptr;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const double *const X = columns.col[Columns::CX], *const Y = columns.col[Columns::CY], *const Z = columns.col[Columns::CZ];
  const double *const VX = columns.col[Columns::CVX], *const VY = columns.col[Columns::CVY], *const VZ = columns.col[Columns::CVZ];
  const double *const VVX = columns.col[Columns::CVVX], *const VVY = columns.col[Columns::CVVY], *const VVZ = columns.col[Columns::CVVZ];
  const double *const M = columns.col[Columns::CM], *const RHOINV = columns.col[Columns::CRHOINV];
  const double *const MPRHO2 = columns.col[Columns::CMPRHO2], *const MRHOINV = columns.col[Columns::CMRHOINV], *const MMURHO = columns.col[Columns::CMMURHO];
  const double *const PRHO2 = columns.col[Columns::CPRHO2];
  const double *const H = columns.col[Columns::CH], *const CS = columns.col[Columns::CC], *const WL = columns.col[Columns::CWALL];
  double *const FX = columns.col[Columns::CSUM0], *const FY = columns.col[Columns::CSUM1], *const FZ = columns.col[Columns::CSUM2];
  const int newton_pair = force->newton_pair;
  const double inv_ftm2v = 1.0 / force->ftm2v;
  const double freeslip = walls.freeslip() ? 1.0 : 0.0;
  const double alpha = set.av_alpha, beta = set.av_beta;
  const double visc_eta2 = set.eta * set.eta;
  // uniform h: hbar, its inverse, the support, the kernel gradient's factor
  // of h and the viscous regularisation are the same for every pair
  const double h_u = model.h_max, hinv_u = 1.0 / model.h_max, suppsq_u = kappa * model.h_max * kappa * model.h_max;
  const double gscale_u = KE::gradient_scale(hinv_u);
  const double m_j = ONE ? one_mass : 1.0, two_mu = 2.0 * one_mu;
  const double eta2hsq_u = visc_eta2 * model.h_max * model.h_max;

  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  // FX, FY, FZ: the sums of the j forces (in 2d no z), zero here and left zero

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Columns::Particle pi = columns.particle(i);
    // force = mass * acceleration / ftm2v; with ONE, times the one m_j
    const double mi = pi.m * inv_ftm2v * m_j;
    const double mi_gscale_u = mi * gscale_u;
    const double murho_i = (ONE ? two_mu : pi.mu) * pi.rhoinv;
    const double rho2inv_i = pi.rhoinv * pi.rhoinv;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0, txi = 0.0, tyi = 0.0, tzi = 0.0;

    // One pair: the force on i (fx, fy, fz).
    // Branch-free, so that the loop below vectorises: a pair outside the
    // support (or a wall-wall pair), or a lane without a pair of the list
    // (valid false), gets F = 0 and adds nothing.
    // The j side comes weighted by m_j (the columns m p / rho^2, m / rho,
    // m mu / rho), so that m_j costs no multiplication here.
    // (captures by value: the stores to the force sums cannot alias them)
    // With TRANS also (tx, ty, tz), the pair's share of m_i a_b / (p_b ftm2v):
    // - m_j (1/rho_i^2 + 1/rho_j^2) m_i grad_i W_ij (sphgrid_transport.h).
    const auto pair = [=](int j, double dx, double dy, double dz, bool valid, double &fx, double &fy,
                          double &fz, double &tx, double &ty, double &tz) SPHGRID_INLINE {
      const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
      double hbar, hinv, suppsq, mi_gscale;
      if (VARH) {
        hbar = 0.5 * (pi.h + H[j]);
        hinv = 1.0 / hbar;
        suppsq = kappa * kappa * hbar * hbar;
        mi_gscale = mi * KE::gradient_scale(hinv);
      } else {
        hbar = h_u;
        hinv = hinv_u;
        suppsq = suppsq_u;
        mi_gscale = mi_gscale_u;
      }
      bool inside = rsq < suppsq;
      if (WALLS) inside = inside & !((pi.wall != 0.0) & (WL[j] != 0.0));    // walls do not act on walls
      // m_i grad_i W_ij = g (x_i - x_j). g comes last (after a square root
      // and the kernel's polynomial): everything else is computed beside
      // it, and g enters with one multiplication,
      //   f = g (press (x_i - x_j) + K v_ij),  press and K carrying m_j
      // (the kernel first, the select after: a select around it leaves some
      // variants scalar)
      const double dfq = SHAPE::dfq_r(sqrt(rsq), hinv);
      const double g = (valid & inside) ? mi_gscale * dfq : 0.0;

      // pressure (Monaghan 1992, eq. 3.3): - m_j (p_i/rho_i^2 + p_j/rho_j^2)
      double press = ONE ? -(pi.prho2 + PRHO2[j]) : -(pi.prho2 * M[j] + MPRHO2[j]);

      if (AV) {    // Monaghan 1992, eq. 4.1-4.2: only approaching pairs
        const double vdotr =
            (pi.v[0] - VX[j]) * dx + (pi.v[1] - VY[j]) * dy + (DIM == 3 ? (pi.vz - VZ[j]) * dz : 0.0);
        const double muij = hbar * vdotr / (rsq + 0.01 * hbar * hbar);
        const double cbar = 0.5 * (pi.c + CS[j]);
        const double rhobar_inv = 2.0 * pi.rhoinv * RHOINV[j] / (pi.rhoinv + RHOINV[j]);
        const double piij = (-alpha * cbar * muij + beta * muij * muij) * rhobar_inv;
        press -= (vdotr < 0.0 ? piij : 0.0) * (ONE ? 1.0 : M[j]);
      }

      fx = press * dx;
      fy = press * dy;
      fz = DIM == 3 ? press * dz : 0.0;

      if (VISC) {    // Morris et al. 1997, eq. 8; free-slip walls exert no shear
        const double on = WALLS ? 1.0 - freeslip * (pi.wall > WL[j] ? pi.wall : WL[j]) : 1.0;
        const double eta2hsq = VARH ? visc_eta2 * hbar * hbar : eta2hsq_u;
        // m_j (mu_i + mu_j) / (rho_i rho_j) = mu_i/rho_i m_j/rho_j + 1/rho_i m_j mu_j/rho_j
        const double mmu = ONE ? murho_i * RHOINV[j] : murho_i * MRHOINV[j] + pi.rhoinv * MMURHO[j];
        const double K = on * mmu * rsq / (rsq + eta2hsq);
        // without walls the viscous velocity is the velocity (values, not a
        // pointer to either column: a pointer select keeps GCC from
        // vectorising the loop)
        fx += K * (WALLS ? pi.vv[0] - VVX[j] : pi.v[0] - VX[j]);
        fy += K * (WALLS ? pi.vv[1] - VVY[j] : pi.v[1] - VY[j]);
        if (DIM == 3) fz += K * (WALLS ? pi.vv[2] - VVZ[j] : pi.vz - VZ[j]);
      }

      fx *= g;
      fy *= g;
      fz *= g;
      if (TRANS) {
        const double rj = RHOINV[j];
        const double tg = -g * (rho2inv_i + rj * rj) * (ONE ? 1.0 : M[j]);
        tx = tg * dx;
        ty = tg * dy;
        tz = DIM == 3 ? tg * dz : 0.0;
      } else
        tx = ty = tz = 0.0;
    };

    if (!evflag) {
      double accx[LANES] = {}, accy[LANES] = {}, accz[LANES] = {};
      double acctx[LANES] = {}, accty[LANES] = {}, acctz[LANES] = {};
      for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
        double fx, fy, fz, tx, ty, tz;
        pair(j, pi.x[0] - X[j], pi.x[1] - Y[j], DIM == 3 ? pi.z - Z[j] : 0.0, valid, fx, fy, fz, tx, ty, tz);
        accx[k] += fx;
        accy[k] += fy;
        // the j of one window are distinct, so the updates of its sums do
        // not conflict
        FX[j] -= fx;
        FY[j] -= fy;
        if (DIM == 3) {
          accz[k] += fz;
          FZ[j] -= fz;
        }
        if (TRANS) {
          acctx[k] += tx;
          accty[k] += ty;
          TX[j] -= tx;
          TY[j] -= ty;
          if (DIM == 3) {
            acctz[k] += tz;
            TZ[j] -= tz;
          }
        }
      });
      fxi = lane_sum(accx);
      fyi = lane_sum(accy);
      if (DIM == 3) fzi = lane_sum(accz);
      if (TRANS) {
        txi = lane_sum(acctx);
        tyi = lane_sum(accty);
        if (DIM == 3) tzi = lane_sum(acctz);
      }
    } else {
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
        const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
        double fx, fy, fz, tx, ty, tz;
        pair(j, dx, dy, dz, true, fx, fy, fz, tx, ty, tz);
        fxi += fx;
        fyi += fy;
        fzi += fz;
        if (newton_pair || j < nlocal) {
          f0[3 * j] -= fx;
          f0[3 * j + 1] -= fy;
          f0[3 * j + 2] -= fz;
        }
        if (TRANS) {
          txi += tx;
          tyi += ty;
          tzi += tz;
          if (newton_pair || j < nlocal) {
            TX[j] -= tx;
            TY[j] -= ty;
            if (DIM == 3) TZ[j] -= tz;
          }
        }
        ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, dx, dy, dz);
      }
    }
    f0[3 * i] += fxi;
    f0[3 * i + 1] += fyi;
    f0[3 * i + 2] += fzi;
    if (TRANS) {
      TX[i] += txi;
      TY[i] += tyi;
      if (DIM == 3) TZ[i] += tzi;
    }
  }

  // with newton off, a ghost j's share is computed by its owner
  if (!evflag) {
    const int nout = newton_pair ? nall : nlocal;
    for (int j = 0; j < nout; j++) {
      f0[3 * j] += FX[j];
      f0[3 * j + 1] += FY[j];
      if (DIM == 3) f0[3 * j + 2] += FZ[j];
      FX[j] = FY[j] = 0.0;
      if (DIM == 3) FZ[j] = 0.0;
    }
    for (int j = nout; j < nall + LANES; j++) {
      FX[j] = FY[j] = 0.0;
      if (DIM == 3) FZ[j] = 0.0;
    }
  }
}

