/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the vector lanes of the pair loops, their masks and sums,
   and the tuning knobs of the neighbour windows and of pruning.

   A pair loop computes LANES pairs at once, one per double of a vector
   register; a neighbour window (sphgrid_windows.h) is LANES consecutive
   particle indices with a bit per lane. The knobs below were chosen by the
   measurements of doc/src/Howto_sphgrid_performance.rst; to repeat one,
   change the constant here and rebuild.
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_SIMD_H
#define LMP_SPHGRID_SIMD_H

namespace LAMMPS_NS {
namespace SPHGrid {

// lanes of the pair loops: the doubles of one vector register
#ifndef SPHGRID_LANES    // -DSPHGRID_LANES=N overrides (a build for another vector width)
#if defined(__AVX512F__)
#define SPHGRID_LANES 8
#elif defined(__AVX__)
#define SPHGRID_LANES 4
#else
#define SPHGRID_LANES 2
#endif
#endif
static constexpr int LANES = SPHGRID_LANES;
static_assert((LANES & (LANES - 1)) == 0, "the lanes are a power of two");
static_assert(LANES <= 8, "a window's lanes are the 8 bits of an unsigned char");

// a function that must inline into its vector loop: a call left in the loop
// body keeps it scalar
#if defined(__GNUC__)
#define SPHGRID_INLINE __attribute__((always_inline))
#else
#define SPHGRID_INLINE
#endif

// Tuning knobs (doc/src/Howto_sphgrid_performance.rst)
// a window of the list holds at least this many pairs; the j of sparser ones are gathered.
// Only AVX-512 has the scatter stores of a gathered block's j-sums: without it GCC leaves
// the blocks scalar, and every window with a pair is cheaper kept (x86-64-v3 on Zen 4, loop
// time: 1.39x faster on the 3D speed deck, 1.26x in 2D, 1.02x in the channel, against 3)
#ifndef SPHGRID_WINDOW_MIN    // -DSPHGRID_WINDOW_MIN=N overrides
#if defined(__AVX512F__)
#define SPHGRID_WINDOW_MIN 3
#else
#define SPHGRID_WINDOW_MIN 1
#endif
#endif
static constexpr int WINDOW_MIN = SPHGRID_WINDOW_MIN;
static_assert(WINDOW_MIN >= 1 && WINDOW_MIN <= LANES, "a window holds 1 to LANES pairs");
// a rest of at most this many j is run pair by pair, not gathered
static constexpr int SCALAR_REST_MAX = 2;
// a pruned window keeps its place with at least this many pairs; the pairs
// of sparser ones move to the rest (1: only empty windows are dropped)
static constexpr int PRUNED_WINDOW_MIN = 1;
// prune auto: the margin that the particles' drift fills in this many steps
static constexpr double PRUNE_INTERVAL = 10;
// a list that lived fewer steps than this is not pruned at its next build
static constexpr int PRUNE_MIN_LIFE = 4;

// a lane's bit in a window's mask (an array, not 1 << k: GCC does not
// vectorise the loop over a variable shift)
static constexpr int LANE_BIT[8] = {1, 2, 4, 8, 16, 32, 64, 128};
// the same, as wide as a double (a reduction over the lanes then vectorises)
static constexpr long long LANE_BIT64[8] = {1, 2, 4, 8, 16, 32, 64, 128};

// the number of bits set in a window's mask
inline int popcount8(int b)
{
#if defined(__GNUC__)
  return __builtin_popcount(b);
#else
  int n = 0;
  for (int k = 0; k < 8; k++) n += (b >> k) & 1;
  return n;
#endif
}

// the sum of a pair loop's per-lane sums, pairwise: log2(LANES) vector adds
// where a sum lane by lane is LANES dependent scalar adds (GCC may not
// reorder a floating-point sum itself)
SPHGRID_INLINE inline double lane_sum(double *acc)
{
  for (int half = LANES / 2; half >= 1; half /= 2)
#pragma omp simd
    for (int k = 0; k < half; k++) acc[k] += acc[k + half];
  return acc[0];
}

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
