/* ----------------------------------------------------------------------
   USER-SPHGRID benchmark: the floors of a pair loop on this machine.

   A half neighbour list of a jittered simple-cubic lattice (h = 1.5 dx,
   support 2h = 3 dx, skin 0.3 dx, the 3D speed deck of bench/), in the
   lattice order that LAMMPS's spatial sort gives. Three loops over it,
   each vectorised like the pair loop (omp simd over the j of one i):

   - memory floor: per candidate j, gather the 10 doubles the force loop
     reads of j (x, v, p/rho^2, 1/rho, m, mu) and update f[j] (3) and
     drho[j] (1) with a few operations only: the cost of moving the data;
     from the pair's record layout (AoS, 128 bytes per particle) and from
     separate arrays (SoA);
   - compute floor: the arithmetic of one pair (sqrt, the Wendland C2
     gradient of sphgrid_kernel.h, one division, ~50 multiply-adds) on data
     already in registers order, read contiguously: the cost of the flops;
   - for reference the sum of both, the cost if nothing overlapped.

   Prints pairs per second for each, per core. No LAMMPS: it measures the
   machine for the loop's data and arithmetic, not our style.
------------------------------------------------------------------------- */

#include "sphgrid_kernel.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using LAMMPS_NS::SPHGrid::KernelEval;
using LAMMPS_NS::SPHGrid::WendlandC2;

struct alignas(64) Record {    // the layout of PairSPHGrid::Particle
  double x[3], h, v[3], m, prho2, rhoinv, mu, c, vv[3], wall;
};

static double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int main(int argc, char **argv)
{
  const int n = argc > 1 ? std::atoi(argv[1]) : 32;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 20;
  const double h = 1.5, supp = 2.0 * h, cut = supp + 0.3;
  const int N = n * n * n;

  std::mt19937 gen(4321);
  std::uniform_real_distribution<double> jit(-0.05, 0.05);
  std::vector<Record> P(N);
  std::vector<double> X(N), Y(N), Z(N), VX(N), VY(N), VZ(N), PR(N), RI(N), M(N), MU(N);
  for (int k = 0; k < N; k++) {
    const int ix = k % n, iy = (k / n) % n, iz = k / (n * n);
    Record &r = P[k];
    r.x[0] = X[k] = ix + jit(gen);
    r.x[1] = Y[k] = iy + jit(gen);
    r.x[2] = Z[k] = iz + jit(gen);
    r.v[0] = VX[k] = 0.01 * jit(gen);
    r.v[1] = VY[k] = 0.01 * jit(gen);
    r.v[2] = VZ[k] = 0.01 * jit(gen);
    r.prho2 = PR[k] = 1.0e-3 * (1.0 + jit(gen));
    r.rhoinv = RI[k] = 1.0e-3;
    r.m = M[k] = 1.0e-3;
    r.mu = MU[k] = 1.0e-3;
    r.h = h;
  }

  // half list by cells of side cut: j > i, r < cut (no periodic images)
  const int nc = (int) (n / cut) + 1;
  std::vector<std::vector<int>> cell(nc * nc * nc);
  auto cid = [&](int k) {
    return ((int) (Z[k] / cut + 0.5 / cut) * nc + (int) (Y[k] / cut + 0.5 / cut)) * nc + (int) (X[k] / cut + 0.5 / cut);
  };
  for (int k = 0; k < N; k++) cell[cid(k)].push_back(k);
  std::vector<int> first(N + 1), nb;
  long inside = 0;
  for (int i = 0; i < N; i++) {
    first[i] = (int) nb.size();
    const int c = cid(i), cx = c % nc, cy = (c / nc) % nc, cz = c / (nc * nc);
    for (int dz = -1; dz <= 1; dz++)
      for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
          const int x = cx + dx, y = cy + dy, z = cz + dz;
          if (x < 0 || y < 0 || z < 0 || x >= nc || y >= nc || z >= nc) continue;
          for (int j : cell[(z * nc + y) * nc + x]) {
            if (j <= i) continue;
            const double ddx = X[i] - X[j], ddy = Y[i] - Y[j], ddz = Z[i] - Z[j];
            const double rsq = ddx * ddx + ddy * ddy + ddz * ddz;
            if (rsq < cut * cut) {
              nb.push_back(j);
              if (rsq < supp * supp) inside++;
            }
          }
        }
  }
  first[N] = (int) nb.size();
  const long cand = (long) nb.size();
  std::vector<double> f(3 * N, 0.0), drho(N, 0.0);

  // memory floor, AoS records: one pair's loads and updates, in a vectorised
  // loop (gathers) and in a scalar one
  auto aos_pair = [&](const Record &pi, int j, double &a0, double &a1, double &a2, double &a3) {
    const Record &pj = P[j];
    const double s = (pi.x[0] - pj.x[0]) + (pi.x[1] - pj.x[1]) + (pi.x[2] - pj.x[2]);
    const double t = pj.prho2 * pj.rhoinv + pj.m * pj.mu;
    const double fx = s * t + pj.v[0], fy = s * t + pj.v[1], fz = s * t + pj.v[2];
    a0 += fx;
    a1 += fy;
    a2 += fz;
    a3 += t;
    f[3 * j] -= fx;
    f[3 * j + 1] -= fy;
    f[3 * j + 2] -= fz;
    drho[j] += t;
  };
  auto add_to_i = [&](int i, double a0, double a1, double a2, double a3) {
    f[3 * i] += a0;
    f[3 * i + 1] += a1;
    f[3 * i + 2] += a2;
    drho[i] += a3;
  };
  auto mem_aos = [&]() {
    for (int i = 0; i < N; i++) {
      double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
#pragma omp simd reduction(+ : a0, a1, a2, a3)
      for (int jj = first[i]; jj < first[i + 1]; jj++) aos_pair(P[i], nb[jj], a0, a1, a2, a3);
      add_to_i(i, a0, a1, a2, a3);
    }
  };
  auto mem_aos_scalar = [&]() {
    for (int i = 0; i < N; i++) {
      double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
#pragma GCC unroll 1
      for (int jj = first[i]; jj < first[i + 1]; jj++) aos_pair(P[i], nb[jj], a0, a1, a2, a3);
      add_to_i(i, a0, a1, a2, a3);
    }
  };
  // memory floor, separate arrays
  auto mem_soa = [&]() {
    for (int i = 0; i < N; i++) {
      const double xi = X[i], yi = Y[i], zi = Z[i];
      double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
#pragma omp simd reduction(+ : a0, a1, a2, a3)
      for (int jj = first[i]; jj < first[i + 1]; jj++) {
        const int j = nb[jj];
        const double s = (xi - X[j]) + (yi - Y[j]) + (zi - Z[j]);
        const double t = PR[j] * RI[j] + M[j] * MU[j];
        const double fx = s * t + VX[j], fy = s * t + VY[j], fz = s * t + VZ[j];
        a0 += fx;
        a1 += fy;
        a2 += fz;
        a3 += t;
        f[3 * j] -= fx;
        f[3 * j + 1] -= fy;
        f[3 * j + 2] -= fz;
        drho[j] += t;
      }
      add_to_i(i, a0, a1, a2, a3);
    }
  };
  // compute floor: the pair's arithmetic on contiguous per-candidate data
  std::vector<double> DX(cand), DY(cand), DZ(cand), DV(cand);
  for (int i = 0; i < N; i++)
    for (int jj = first[i]; jj < first[i + 1]; jj++) {
      const int j = nb[jj];
      DX[jj] = X[i] - X[j];
      DY[jj] = Y[i] - Y[j];
      DZ[jj] = Z[i] - Z[j];
      DV[jj] = VX[i] - VX[j];
    }
  using KE = KernelEval<3, WendlandC2>;
  double sink = 0.0;
  auto compute = [&]() {
    const double hinv = 1.0 / h, suppsq = supp * supp, e2 = 1.0e-4 * h * h;
    const double Pi = 1.0e-3, ri = 1.0e-3, mui = 1.0e-3, mi = 1.0e-3;
    double a0 = 0, a1 = 0, a2 = 0, a3 = 0;
#pragma omp simd reduction(+ : a0, a1, a2, a3)
    for (long k = 0; k < cand; k++) {
      const double dx = DX[k], dy = DY[k], dz = DZ[k];
      // the j fields, arbitrary but live: derived from the candidate's own data
      const double pj = 1.0e-3 + 1.0e-6 * dx, rj = 1.0e-3 + 1.0e-7 * dy, mj = 1.0e-3, muj = 1.0e-3;
      const double cvx = DV[k], cvy = 0.5 * DV[k], cvz = 0.25 * DV[k];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double F = rsq < suppsq ? KE::gradient_factor(std::sqrt(rsq), hinv) : 0.0;
      const double s = -(Pi + pj) * F;
      const double vdotr = cvx * dx + cvy * dy + cvz * dz;
      const double kv = (mui + muj) * F * rsq * ri * rj / (rsq + e2);
      const double mm = mi * mj;
      const double fx = (s * dx + kv * cvx) * mm, fy = (s * dy + kv * cvy) * mm, fz = (s * dz + kv * cvz) * mm;
      a0 += fx;
      a1 += fy;
      a2 += fz;
      a3 += mj * vdotr * F;
    }
    sink += a0 + a1 + a2 + a3;
  };

  auto best = [&](auto &&fn) {
    double t = 1e300;
    for (int r = 0; r < reps; r++) {
      const double t0 = now();
      fn();
      t = std::min(t, now() - t0);
    }
    return t;
  };
  const double t_aos = best(mem_aos), t_soa = best(mem_soa), t_cmp = best(compute);
  const double t_aos_scalar = best(mem_aos_scalar);
  std::printf("{\"particles\": %d, \"candidates\": %ld, \"pairs_inside\": %ld,\n", N, cand, inside);
  std::printf(" \"memory_floor_aos_pairs_per_s\": %.4g, \"memory_floor_soa_pairs_per_s\": %.4g,\n",
              inside / t_aos, inside / t_soa);
  std::printf(" \"memory_floor_aos_scalar_pairs_per_s\": %.4g,\n", inside / t_aos_scalar);
  std::printf(" \"compute_floor_pairs_per_s\": %.4g, \"no_overlap_aos_pairs_per_s\": %.4g,\n", inside / t_cmp,
              inside / (t_aos + t_cmp));
  std::printf(" \"check\": %.3g}\n", sink + f[0] + drho[0]);
  return 0;
}
