/* ----------------------------------------------------------------------
   USER-SPHGRID: the per-particle columns of the pair loops (see
   sphgrid_columns.h)
------------------------------------------------------------------------- */

#include "sphgrid_columns.h"

#include "atom.h"
#include "domain.h"
#include "memory.h"
#include "sphgrid_terms.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;
using namespace SPHGrid;

// the whole Tait exponents with a vector loop of their own
static constexpr int TAIT_WHOLE_GAMMA_MAX = 8;

Columns::Columns(LAMMPS *lmp) : Pointers(lmp), colstore(nullptr), columns_set(0), nmax(0)
{
  for (auto &c : col) c = nullptr;
}

Columns::~Columns()
{
  memory->destroy(colstore);
}

int Columns::count(int set)
{
  int n = 0;
  for (int c = 0; c < NCOLUMNS; c++) n += (set >> c) & 1;
  return n;
}

int Columns::used_set(bool artificial, bool walls, int dim, int optional, bool one_mass)
{
  int set = 0;
  for (int c = 0; c < NCOLUMNS; c++) {
    bool used = true;
    switch (c) {
      case CC:
        used = artificial;
        break;
      case CVVX:    // the viscous velocity: with walls the loops read it for every pair
      case CVVY:
      case CVVZ:
      case CWALL:
        used = walls;
        break;
      case CRHO:
        used = optional & (DIFFUSION | SHIFTING);
        break;
      case CMPRHO2:    // the j side weighted by m_j: not with one mass (sphgrid_loops.cpp)
      case CMRHOINV:
      case CMMURHO:
        used = !one_mass;
        break;
      case CVOL:
        used = optional & (DIFFUSION | SHIFTING);
        break;
      case CSURFACE:
        used = optional & SHIFTING;
        break;
      case CGX:
      case CGY:
        used = optional & GRADIENT;
        break;
      case CGZ:
        used = (optional & GRADIENT) && dim == 3;
        break;
      case CZ:
      case CZM:
      case CVZ:
      case CSUM2:    // the z forces; in 2d the density loops use CSUM0 only
        used = dim == 3;
        break;
      default:
        break;
    }
    if (used) set |= 1 << c;
  }
  return set;
}

bool Columns::grow(int n, int set)
{
  // (a new pair_style may have changed the set of columns in use)
  if (n <= nmax && colstore && set == columns_set) return false;
  const int used = count(set);
  nmax = atom->nmax > n ? atom->nmax : n;
  columns_set = set;
  memory->destroy(colstore);
  const bigint len = nmax + LANES;
  memory->create(colstore, (used + 1) * len, "pair:col");
  // all zeros: the zero column, and the sum columns, which every pass leaves
  // zero (the pair loops, sphgrid_loops.cpp)
  double *const zero = colstore + used * len;
  for (bigint k = 0; k < (used + 1) * len; k++) colstore[k] = 0.0;
  int next = 0;
  for (int c = 0; c < NCOLUMNS; c++) col[c] = ((set >> c) & 1) ? colstore + (next++) * len : zero;
  return true;
}

double Columns::fill_motion(int n, const double *h, const double *x0, bigint x0_len, bool variable_h,
                            double kappa, bool viscous)
{
  const int dim = domain->dimension;
  // (with one h for all, the loops use h_max, not a particle's h: its
  // change is h - h, 0)
  const double *const h0 = x0 && variable_h ? x0 + dim * x0_len : h;
  double drift = 0.0;
  dispatch_bits<8>((dim == 3) | (x0 ? 2 : 0) | (viscous ? 4 : 0), [&](auto bits) {
    constexpr int B = decltype(bits)::value;
    drift = motion<(B & 1) ? 3 : 2, (B & 2) != 0, (B & 4) != 0>(n, h, x0, x0_len, h0, kappa);
  });
  return drift;
}

// position, velocity and midpoint columns (with VISCOUS the viscous
// velocity's too); with DRIFT, the drift since the last prune
// (sphgrid_windows.cpp) as they are written
template <int DIM, bool DRIFT, bool VISCOUS>
double Columns::motion(int n, const double *h, const double *xprune, bigint xprune_len,
                            const double *const H0, double kappa)
{
  if (n == 0) return 0.0;
  const double *const x = &atom->x[0][0], *const v = &atom->v[0][0];
  // the continuity rate's midpoint x^{n+1/2} = x^{n+1} - dt/2 v^{n+1/2}
  // (at set-up no step is taken: the current positions)
  const double half_dt = update->setupflag ? 0.0 : 0.5 * update->dt;
  // (local pointers: a member read in the loop keeps it scalar)
  double *cx[3], *cv[3], *cxm[3], *cvv[3];
  const double *x0[3];
  for (int k = 0; k < 3; k++) {
    cx[k] = col[CX + k];
    cv[k] = col[CVX + k];
    cxm[k] = col[CXM + k];
    cvv[k] = col[CVVX + k];
    x0[k] = xprune + k * xprune_len;
  }
  double d2 = 0.0, dh = 0.0;
#pragma omp simd reduction(max : d2, dh)
  for (int i = 0; i < n; i++) {
    double a = 0.0, b = 0.0;
    for (int k = 0; k < DIM; k++) {
      const double xk = x[3 * i + k], vk = v[3 * i + k], xm = xk - half_dt * vk;
      cx[k][i] = xk;
      cv[k][i] = vk;
      cxm[k][i] = xm;
      if (VISCOUS) cvv[k][i] = vk;
      if (DRIFT) {
        const double d = xk - x0[k][i], m = xm - x0[k][i];
        a += d * d;
        b += m * m;
      }
    }
    if (DRIFT) {
      const double e = fabs(h[i] - H0[i]);
      d2 = d2 > a ? d2 : a;
      d2 = d2 > b ? d2 : b;
      dh = dh > e ? dh : e;
    }
  }
  return DRIFT ? 2.0 * sqrt(d2) + kappa * dh : 0.0;
}

void Columns::fill_constants(int n, const double *h, const Model &model)
{
  const int *type = atom->type;
  const double *rmass = atom->rmass, *mass = atom->mass;
  double *const H = col[CH], *const M = col[CM], *const MU = col[CMU];
  for (int i = 0; i < n; i++) {
    H[i] = h[i];
    M[i] = rmass ? rmass[i] : mass[type[i]];
    MU[i] = model.material[type[i]].mu;
  }
}

void Columns::fill_wall_flags(int n, int wallbit)
{
  const int *mask = atom->mask;
  double *const flag = col[CWALL];
  for (int i = 0; i < n; i++) flag[i] = (mask[i] & wallbit) ? 1.0 : 0.0;
}

void Columns::pad(int n)
{
  for (int k = 0; k < NCOLUMNS; k++)
    if ((columns_set >> k) & 1)
      for (int i = n; i < n + LANES; i++) col[k][i] = 0.0;
}

void Columns::volume_columns(int n, const double *rho, bool density, bool one_mass, const Model &model,
                             int wallbit)
{
  double *const R = col[CRHO], *const V = col[CVOL];
  const double *const M = col[CM];
  const int *type = atom->type, *mask = atom->mask;
  for (int i = 0; i < n; i++) {
    if (density) R[i] = rho[i];
    const double r = (wallbit && (mask[i] & wallbit)) ? model.material[type[i]].rho0 : rho[i];
    V[i] = (one_mass ? 1.0 : M[i]) / r;
  }
}

// one particle's columns from its density r and pressure p (the arithmetic
// of the vector loop tait_columns(); with one mass the mass-weighted columns
// have no storage, used_set())
SPHGRID_INLINE inline void Columns::density_row(int i, double r, double p, const Model &model, bool artificial,
                                                bool one_mass)
{
  const double ri = 1.0 / r, pr2 = p * ri * ri;
  const double m = col[CM][i];
  col[CRHOINV][i] = ri;
  col[CPRHO2][i] = pr2;
  if (!one_mass) {
    col[CMPRHO2][i] = m * pr2;
    col[CMRHOINV][i] = m * ri;
    col[CMMURHO][i] = m * ri * col[CMU][i];
  }
  if (artificial) col[CC][i] = model.material[atom->type[i]].sound_speed(r);
}

void Columns::density_columns(int from, int to, bool eos, const Model &model, const double *rho,
                              double *p, bool artificial, bool one_mass)
{
  const std::vector<Material> &mat = model.material;
  // one Tait material for all, of a whole gamma (water's 7): a vector loop
  if (eos && to - from > 1 && !artificial) {
    bool one = mat[1].eos == Material::TAIT;
    for (int t = 2; t <= atom->ntypes; t++)
      one = one && mat[t].eos == mat[1].eos && mat[t].rho0 == mat[1].rho0 && mat[t].B == mat[1].B &&
          mat[t].gamma == mat[1].gamma && mat[t].pb == mat[1].pb;
    const int g = mat[1].igamma;
    if (one && g >= 1 && g <= TAIT_WHOLE_GAMMA_MAX) {
      // (with one mass, the force loop reads no mass-weighted columns)
      dispatch_bits<2 * TAIT_WHOLE_GAMMA_MAX>((g - 1) | (one_mass ? 0 : TAIT_WHOLE_GAMMA_MAX), [&](auto bits) {
        constexpr int B = decltype(bits)::value;
        tait_columns<B % TAIT_WHOLE_GAMMA_MAX + 1, (B >= TAIT_WHOLE_GAMMA_MAX)>(from, to, mat[1], rho, p);
      });
      return;
    }
  }
  const int *type = atom->type;
  for (int i = from; i < to; i++) {
    if (eos) p[i] = mat[type[i]].pressure(rho[i]);
    density_row(i, rho[i], p[i], model, artificial, one_mass);
  }
}

void Columns::density_columns_of(const int *index, int n, const Model &model, const double *rho,
                                 const double *p, bool artificial, bool one_mass)
{
  for (int q = 0; q < n; q++) {
    const int i = index[q];
    density_row(i, rho[i], p[i], model, artificial, one_mass);
  }
}

// density_columns() for one Tait material of exponent G: the same
// arithmetic (Material::pressure()) without a call per particle; the
// mass-weighted columns only with MASS
template <int G, bool MASS>
void Columns::tait_columns(int from, int to, const Material &mat, const double *const rho, double *const p)
{
  const double B = mat.B, rho0 = mat.rho0, pb = mat.pb;
  double *const prho2 = col[CPRHO2], *const rhoinv = col[CRHOINV];
  const double *const mass = col[CM], *const mu = col[CMU];
  double *const mprho2 = col[CMPRHO2], *const mrhoinv = col[CMRHOINV], *const mmurho = col[CMMURHO];
#pragma omp simd simdlen(SPHGRID_LANES)
  for (int i = from; i < to; i++) {
    const double r = rho[i];
    const double press = Material::tait(B, Material::whole_power<G>(r / rho0), pb);
    const double ri = 1.0 / r, pr2 = press * ri * ri;
    p[i] = press;
    rhoinv[i] = ri;
    prho2[i] = pr2;
    if (MASS) {
      mprho2[i] = mass[i] * pr2;
      mrhoinv[i] = mass[i] * ri;
      mmurho[i] = mass[i] * ri * mu[i];
    }
  }
}

double Columns::memory_usage() const
{
  // the used columns and the zero column
  return colstore ? (double) (count(columns_set) + 1) * (nmax + LANES) * sizeof(double) : 0.0;
}

/* ---------------------------------------------------------------------- */

SumColumns::SumColumns(LAMMPS *lmp, const char *name_, int ncol_) :
    Pointers(lmp), name(name_), store(nullptr), nmax(0), ncol(ncol_ < NMAX ? ncol_ : NMAX)
{
  for (auto &s : sum) s = nullptr;
}

SumColumns::~SumColumns()
{
  memory->destroy(store);
}

void SumColumns::grow(int n)
{
  if (n <= nmax && store) return;
  nmax = atom->nmax > n ? atom->nmax : n;
  memory->destroy(store);
  const bigint len = nmax + LANES;
  memory->create(store, ncol * len, name);
  for (bigint k = 0; k < ncol * len; k++) store[k] = 0.0;
  for (int c = 0; c < ncol; c++) sum[c] = store + c * len;
}

int SumColumns::pack(int first, int n, int ns, double *buf) const
{
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int c = 0; c < ns; c++) buf[m++] = sum[c][i];
  return m;
}

void SumColumns::unpack(int n, const int *list, int ns, const double *buf)
{
  int m = 0;
  for (int k = 0; k < n; k++)
    for (int c = 0; c < ns; c++) sum[c][list[k]] += buf[m++];
}

void SumColumns::clear(int n, int ns)
{
  for (int c = 0; c < ns; c++)
    for (int i = 0; i < n + LANES; i++) sum[c][i] = 0.0;
}

double SumColumns::memory_usage() const
{
  return store ? double(ncol) * (nmax + LANES) * sizeof(double) : 0.0;
}
