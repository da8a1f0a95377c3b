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
    const int b = bits[e];
#pragma omp simd simdlen(SPHGRID_LANES)
    for (int k = 0; k < LANES; k++) {    // SPHGRID_VECTOR_LOOP: unittest/check_vectorised.py
      body(k, j0 + k, (b & LANE_BIT[k]) != 0);
    }
  }
  // a short rest costs less pair by pair than as a gathered block
  const int r0 = w.rest_start[ii], r1 = w.rest_start[ii + 1];
  if (r1 - r0 <= SCALAR_REST_MAX) {
    for (int q = r0; q < r1; q++) body(0, rest[q], true);
    return;
  }
  for (int q0 = r0; q0 < r1; q0 += LANES) {
#pragma omp simd simdlen(SPHGRID_LANES)
    for (int k = 0; k < LANES; k++) {    // SPHGRID_VECTOR_LOOP: unittest/check_vectorised.py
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
    dispatch_bits<NTERMS>(terms & RATE_TERMS, [&](auto bits) {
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
   A constant factor of every g (the kernel's factor of h, for one h) is
   left out of g and multiplies the sums instead: out_j += scale * sum.
   With newton off, a ghost j's share is left to its owner.
------------------------------------------------------------------------- */

template <bool ONE, class G>
void PairSPHGrid::symmetric_pair_sum(double *out, double scale, bool add, G &&g_in)
{
  // a local copy, whose captures the stores to S below cannot alias
  const typename std::decay<G>::type g = g_in;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const double *const M = columns.col[Columns::CM];
  double *const S = columns.col[Columns::CSUM0];    // zero here, and left zero
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const Columns::Particle pi = columns.particle(i);
    double acc[LANES] = {};
    for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
      // every lane computes; g is 0 for a lane without a pair
      const double gij = g(pi, j, valid);
      // (ONE: the one mass multiplies the sums, not each pair)
      acc[k] += ONE ? gij : M[j] * gij;
      // the j of one window are distinct
      S[j] += ONE ? gij : pi.m * gij;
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

template <int DIM, class SHAPE, int TERMS> void PairSPHGrid::eval_rate()
{
  using KE = KernelEval<DIM, SHAPE>;
  constexpr bool WALLS = TERMS & WALL;
  constexpr bool VARH = TERMS & VARIABLE_H;
  const double kappa = SHAPE::kappa;
  const double hinv_u = 1.0 / model.h_max, suppsq_u = kappa * model.h_max * kappa * model.h_max;

  // the midpoint positions x - dt/2 v (prepare_particles())
  const double *const X = columns.col[Columns::CXM], *const Y = columns.col[Columns::CYM], *const Z = columns.col[Columns::CZM];
  const double *const VX = columns.col[Columns::CVX], *const VY = columns.col[Columns::CVY], *const VZ = columns.col[Columns::CVZ];
  const double *const H = columns.col[Columns::CH], *const WL = columns.col[Columns::CWALL];

  // v_ij . grad_i W_ij at the midpoint x_ij - dt/2 v_ij (in 2d without z);
  // for one h the kernel's factor of h multiplies the sums, not each pair
  const double scale = VARH ? 1.0 : KE::gradient_scale(hinv_u);
  symmetric_pair_sum<bool(TERMS & ONE_MASS)>(fix->drho(), scale, false, [=](const Columns::Particle &pi, int j, bool valid) SPHGRID_INLINE {
    const double vx = pi.v[0] - VX[j], vy = pi.v[1] - VY[j];
    const double vz = DIM == 3 ? pi.vz - VZ[j] : 0.0;
    const double dx = pi.xm[0] - X[j], dy = pi.xm[1] - Y[j];
    const double dz = DIM == 3 ? pi.zm - Z[j] : 0.0;
    const double rsq = DIM == 3 ? dx * dx + dy * dy + dz * dz : dx * dx + dy * dy;
    double hinv, suppsq;
    if (VARH) {
      const double hbar = 0.5 * (pi.h + H[j]);
      hinv = 1.0 / hbar;
      suppsq = kappa * kappa * hbar * hbar;
    } else {
      hinv = hinv_u;
      suppsq = suppsq_u;
    }
    bool inside = valid & (rsq < suppsq);
    if (WALLS) inside = inside & !((pi.wall != 0.0) & (WL[j] != 0.0));
    const double F = inside ? (VARH ? KE::gradient_scale(hinv) : 1.0) * SHAPE::dfq_r(sqrt(rsq), hinv) : 0.0;
    return (DIM == 3 ? vx * dx + vy * dy + vz * dz : vx * dx + vy * dy) * F;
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

  symmetric_pair_sum<false>(rho, 1.0, true, [=](const Columns::Particle &pi, int j, bool valid) SPHGRID_INLINE {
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
    dispatch_bits<NTERMS>(terms, [&](auto bits) {
      eval_forces<decltype(dim)::value, decltype(shape), decltype(bits)::value>();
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
  const double kappa = SHAPE::kappa;

  double *const f0 = &atom->f[0][0];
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
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    double fxi = 0.0, fyi = 0.0, fzi = 0.0;

    // One pair: the force on i (fx, fy, fz).
    // Branch-free, so that the loop below vectorises: a pair outside the
    // support (or a wall-wall pair), or a lane without a pair of the list
    // (valid false), gets F = 0 and adds nothing.
    // The j side comes weighted by m_j (the columns m p / rho^2, m / rho,
    // m mu / rho), so that m_j costs no multiplication here.
    // (captures by value: the stores to the force sums cannot alias them)
    const auto pair = [=](int j, double dx, double dy, double dz, bool valid, double &fx, double &fy,
                          double &fz) SPHGRID_INLINE {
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
    };

    if (!evflag) {
      double accx[LANES] = {}, accy[LANES] = {}, accz[LANES] = {};
      for_neighbors(ii, i, [&](int k, int j, bool valid) SPHGRID_INLINE {
        double fx, fy, fz;
        pair(j, pi.x[0] - X[j], pi.x[1] - Y[j], DIM == 3 ? pi.z - Z[j] : 0.0, valid, fx, fy, fz);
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
      });
      fxi = lane_sum(accx);
      fyi = lane_sum(accy);
      if (DIM == 3) fzi = lane_sum(accz);
    } else {
      for (int jj = 0; jj < jnum; jj++) {
        const int j = jlist[jj] & NEIGHMASK;
        const double dx = pi.x[0] - X[j], dy = pi.x[1] - Y[j];
        const double dz = DIM == 3 ? pi.z - Z[j] : 0.0;
        double fx, fy, fz;
        pair(j, dx, dy, dz, true, fx, fy, fz);
        fxi += fx;
        fyi += fy;
        fzi += fz;
        if (newton_pair || j < nlocal) {
          f0[3 * j] -= fx;
          f0[3 * j + 1] -= fy;
          f0[3 * j + 2] -= fz;
        }
        ev_tally_xyz(i, j, nlocal, newton_pair, 0.0, 0.0, fx, fy, fz, dx, dy, dz);
      }
    }
    f0[3 * i] += fxi;
    f0[3 * i + 1] += fyi;
    f0[3 * i + 2] += fzi;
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

