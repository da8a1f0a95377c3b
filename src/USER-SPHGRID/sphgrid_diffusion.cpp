/* ----------------------------------------------------------------------
   USER-SPHGRID: density diffusion (see sphgrid_diffusion.h); its pair
   loops are in sphgrid_loops.cpp (eval_rate, eval_density_gradient)
------------------------------------------------------------------------- */

#include "sphgrid_diffusion.h"

#include "atom.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace SPHGrid;

Diffusion::Diffusion(LAMMPS *lmp) : Pointers(lmp), sums(lmp, "pair:diffusion") {}

Diffusion::~Diffusion() = default;

bool Diffusion::parse(const std::string &word, int &kind)
{
  if (word == "none") kind = NONE;
  else if (word == "molteni") kind = MOLTENI;
  else if (word == "antuono") kind = ANTUONO;
  else if (word == "fourtakas") kind = FOURTAKAS;
  else return false;
  return true;
}

const char *Diffusion::name_of(int kind)
{
  switch (kind) {
    case MOLTENI: return "molteni";
    case ANTUONO: return "antuono";
    case FOURTAKAS: return "fourtakas";
    default: return "none";
  }
}

double Diffusion::coefficient(const Model &model) const
{
  double c0 = 0.0;
  for (std::size_t t = 1; t < model.material.size(); t++) c0 = c0 > model.material[t].c0 ? c0 : model.material[t].c0;
  return 2.0 * settings.delta * c0;
}

/* ----------------------------------------------------------------------
   the sums' layout: L^-1 as its upper triangle (2d: xx xy yy; 3d: xx xy xz
   yy yz zz), then the gradient (x y [z])
------------------------------------------------------------------------- */

void Diffusion::finish_gradient(int nlocal, int nall, int dim, int wallbit, double *const *G, double vscale)
{
  // det of the sums is vscale^-dim det L^-1
  const double det_min = DET_MIN / (dim == 3 ? vscale * vscale * vscale : vscale * vscale);
  const int *mask = atom->mask;
  double *const *s = sums.col();
  for (int i = 0; i < nlocal; i++) {
    double g[3] = {0.0, 0.0, 0.0};
    const bool wall = wallbit && (mask[i] & wallbit);
    if (dim == 2) {
      const double a = s[0][i], b = s[1][i], d = s[2][i];
      const double det = a * d - b * b;
      if (!wall && det > det_min) {
        const double gx = s[3][i], gy = s[4][i];
        g[0] = (d * gx - b * gy) / det;
        g[1] = (a * gy - b * gx) / det;
      }
    } else {
      const double a = s[0][i], b = s[1][i], c = s[2][i], d = s[3][i], e = s[4][i], f = s[5][i];
      // the cofactors of the symmetric [[a b c] [b d e] [c e f]]
      const double A = d * f - e * e, B = c * e - b * f, C = b * e - c * d;
      const double det = a * A + b * B + c * C;
      if (!wall && det > det_min) {
        const double D = a * f - c * c, E = b * c - a * e, F = a * d - b * b;
        const double gx = s[6][i], gy = s[7][i], gz = s[8][i];
        g[0] = (A * gx + B * gy + C * gz) / det;
        g[1] = (B * gx + D * gy + E * gz) / det;
        g[2] = (C * gx + E * gy + F * gz) / det;
      }
    }
    for (int k = 0; k < dim; k++) G[k][i] = g[k];
  }
  sums.clear(nall, nsums(dim));
}

void Diffusion::hydrostatic_gradient(int n, int dim, const Model &model, const double *accel, int wallbit,
                                     const double *rho, double *const *G) const
{
  const int *type = atom->type, *mask = atom->mask;
  for (int i = 0; i < n; i++) {
    const Material &m = model.material[type[i]];
    // rho / c^2 at rho_i: rho/c0^2 for the linear law; for Tait
    // c^2 = c0^2 (rho/rho0)^(gamma-1), so rho/c^2 = (rho0/c0^2) x^2 / x^gamma, x = rho/rho0
    double f = 0.0;
    if (!(wallbit && (mask[i] & wallbit))) {
      const double x = rho[i] / m.rho0;
      f = (m.eos == Material::TAIT ? m.rho0 * x * x / m.gamma_power(x) : rho[i]) / (m.c0 * m.c0);
    }
    for (int k = 0; k < dim; k++) G[k][i] = f * accel[k];
  }
}
