/* ----------------------------------------------------------------------
   USER-SPHGRID: particle shifting (see sphgrid_shifting.h); its pair loop
   is in sphgrid_loops.cpp (eval_shifting)
------------------------------------------------------------------------- */

#include "sphgrid_shifting.h"

#include "atom.h"

#include <cmath>
#include <mpi.h>

using namespace LAMMPS_NS;
using namespace SPHGrid;

Shifting::Shifting(LAMMPS *lmp) : Pointers(lmp), sums(lmp, "pair:shifting") {}

Shifting::~Shifting() = default;

bool Shifting::parse(const std::string &word, int &kind)
{
  if (word == "none") kind = NONE;
  else if (word == "sun") kind = SUN;
  else return false;
  return true;
}

double Shifting::spacing(const Model &model, int groupbit) const
{
  const int *type = atom->type, *mask = atom->mask;
  const double *rmass = atom->rmass, *mass = atom->mass;
  double local[2] = {0.0, 0.0}, all[2];
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit) || (model.wallbit && (mask[i] & model.wallbit))) continue;
    local[0] += (rmass ? rmass[i] : mass[type[i]]) / model.material[type[i]].rho0;
    local[1] += 1.0;
  }
  MPI_Allreduce(local, all, 2, MPI_DOUBLE, MPI_SUM, world);
  if (all[1] == 0.0) return 0.0;
  return std::pow(all[0] / all[1], 1.0 / model.kernel.dim);
}

// the smallest eigenvalue of a symmetric matrix given by its upper triangle
static double smallest_eigenvalue(int dim, const double *u)
{
  if (dim == 2) {
    const double m = 0.5 * (u[0] + u[2]), d = 0.5 * (u[0] - u[2]);
    return m - std::sqrt(d * d + u[1] * u[1]);
  }
  // Smith, Commun. ACM 4 (1961) 168: the eigenvalues of a symmetric 3x3
  const double a = u[0], b = u[1], c = u[2], d = u[3], e = u[4], f = u[5];
  const double p1 = b * b + c * c + e * e;
  const double q = (a + d + f) / 3.0;
  if (p1 == 0.0) return std::fmin(a, std::fmin(d, f));
  const double p2 = (a - q) * (a - q) + (d - q) * (d - q) + (f - q) * (f - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  // det((M - q I) / p) / 2
  const double A = (a - q) / p, D = (d - q) / p, F = (f - q) / p, B = b / p, C = c / p, E = e / p;
  double r = 0.5 * (A * (D * F - E * E) - B * (B * F - E * C) + C * (B * E - D * C));
  r = r < -1.0 ? -1.0 : (r > 1.0 ? 1.0 : r);
  const double phi = std::acos(r) / 3.0;
  return q + 2.0 * p * std::cos(phi + 2.0 * M_PI / 3.0);
}

static bool in_fluid(const int *mask, int i, int groupbit, int wallbit)
{
  return (mask[i] & groupbit) && !(wallbit && (mask[i] & wallbit));
}

int Shifting::classify(int nlocal, int dim, int groupbit, int wallbit, double *surface) const
{
  const int *mask = atom->mask;
  const int nb = dim == 3 ? 6 : 3;
  double *const *s = sums.col();
  int count = 0;
  for (int i = 0; i < nlocal; i++) {
    double b[6];
    for (int c = 0; c < nb; c++) b[c] = s[c][i];
    const bool on = in_fluid(mask, i, groupbit, wallbit) && smallest_eigenvalue(dim, b) < LAMBDA_SURFACE;
    surface[i] = on ? 1.0 : 0.0;
    count += on;
  }
  return count;
}

void Shifting::finish(int nlocal, int nall, int dim, int groupbit, int wallbit, const double *h, double *us,
                      bool near, bool given)
{
  const int *mask = atom->mask;
  double **v = atom->v;
  double U = 0.0;
  if (!given) {
    double umax = 0.0, u_all;
    for (int i = 0; i < nlocal; i++)
      if (in_fluid(mask, i, groupbit, wallbit)) {
        const double u2 = v[i][0] * v[i][0] + v[i][1] * v[i][1] + (dim == 3 ? v[i][2] * v[i][2] : 0.0);
        umax = umax > u2 ? umax : u2;
      }
    MPI_Allreduce(&umax, &u_all, 1, MPI_DOUBLE, MPI_MAX, world);
    U = std::sqrt(u_all);
  }

  const int nb = dim == 3 ? 6 : 3;
  double *const *s = sums.col();
  const double *const close = s[near_column(dim)];
  for (int i = 0; i < nlocal; i++) {
    double u[3] = {0.0, 0.0, 0.0};
    // (u . grad) of v (rows 0 .. dim-1) and of rho (row dim)
    double change[4] = {0.0, 0.0, 0.0, 0.0};
    if (in_fluid(mask, i, groupbit, wallbit)) {
      // the wall particles' part of C (C_w) and the density gradient's sums after it
      const int cw = nb + 2 * dim + dim * dim;
      if (given) {
        // another term's u_s (the transport velocity): only the corrections
        for (int k = 0; k < dim; k++) u[k] = us[NSTATE * i + k];
      } else {
        double C[3], S[3];
        double cc = 0.0, sc = 0.0;
        for (int k = 0; k < dim; k++) {
          C[k] = s[nb + k][i];
          S[k] = s[nb + dim + k][i];
          cc += C[k] * C[k];
          sc += S[k] * C[k];
        }
        // near a free surface: only the part tangential to it (normal -C/|C|)
        if (near && close[i] > 0.0 && cc > 0.0)
          for (int k = 0; k < dim; k++) S[k] -= sc / cc * C[k];
        const double f = -settings.A * U * h[i];
        for (int k = 0; k < dim; k++) u[k] = f * S[k];
        // no shift toward a wall: C_w points to it
        double uw = 0.0, ww = 0.0;
        for (int k = 0; k < dim; k++) {
          uw += u[k] * s[cw + k][i];
          ww += s[cw + k][i] * s[cw + k][i];
        }
        if (uw > 0.0 && ww > 0.0)
          for (int k = 0; k < dim; k++) u[k] -= uw / ww * s[cw + k][i];
      }
      // grad q = M B^-1 (M the sums of q_j - q_i, B symmetric) for q = v_a
      // and rho, then (u . grad) q; the density's sums follow C_w
      double M[4][3], Binv[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
      for (int a = 0; a < dim; a++)
        for (int b = 0; b < dim; b++) M[a][b] = s[nb + 2 * dim + a * dim + b][i];
      for (int b = 0; b < dim; b++) M[dim][b] = s[cw + dim + b][i];
      if (dim == 2) {
        const double p = s[0][i], q = s[1][i], r = s[2][i], det = p * r - q * q;
        if (det > DET_MIN) {
          Binv[0][0] = r / det;
          Binv[0][1] = Binv[1][0] = -q / det;
          Binv[1][1] = p / det;
        }
      } else {
        const double a = s[0][i], b = s[1][i], c = s[2][i], d = s[3][i], e = s[4][i], g = s[5][i];
        const double A0 = d * g - e * e, B0 = c * e - b * g, C0 = b * e - c * d;
        const double det = a * A0 + b * B0 + c * C0;
        if (det > DET_MIN) {
          Binv[0][0] = A0 / det;
          Binv[0][1] = Binv[1][0] = B0 / det;
          Binv[0][2] = Binv[2][0] = C0 / det;
          Binv[1][1] = (a * g - c * c) / det;
          Binv[1][2] = Binv[2][1] = (b * c - a * e) / det;
          Binv[2][2] = (a * d - b * b) / det;
        }
      }
      for (int a = 0; a <= dim; a++)
        for (int c = 0; c < dim; c++) {
          double grad = 0.0;    // d q_a / d x_c
          for (int b = 0; b < dim; b++) grad += M[a][b] * Binv[b][c];
          change[a] += u[c] * grad;
        }
    }
    for (int k = 0; k < 3; k++) {
      us[NSTATE * i + k] = u[k];
      us[NSTATE * i + 3 + k] = k < dim ? change[k] : 0.0;
    }
    us[NSTATE * i + 6] = change[dim];
  }
  sums.clear(nall, nsums(dim) + 1);
}
