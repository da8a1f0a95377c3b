/* -*- c++ -*- ----------------------------------------------------------
   USER-SPHGRID: the optional terms of the pair loops and the one way a
   set of run-time flags becomes a template instantiation.

   Each term a deck can switch on is a bit of Term. derive_terms() is the
   only place that works the bits out (pair sphgrid, once per step), and
   dispatch_bits() the only table that turns bits into a call of the
   instantiation compiled for them: the pair loops, the Tait columns and
   fix sphgrid's half step all go through it. A term a deck does not switch
   on is not compiled into the loop it runs.

   Adding a term: a bit here, its condition in derive_terms(), an
   'if constexpr' in the loop that computes it (doc/src/Developer_sphgrid.rst).
------------------------------------------------------------------------- */

#ifndef LMP_SPHGRID_TERMS_H
#define LMP_SPHGRID_TERMS_H

#include <type_traits>
#include <utility>

namespace LAMMPS_NS {
namespace SPHGrid {

  enum Term {
    VISCOSITY = 1,     // Morris viscosity (some type has mu > 0)
    ARTIFICIAL = 2,    // Monaghan artificial viscosity
    WALL = 4,          // Adami walls
    VARIABLE_H = 8,    // h differs between particles (else hbar = h for every pair)
    ONE_MASS = 16,     // one mass and one viscosity for every particle (no m_j per pair)
    NTERMS = 32,       // the force loop's bit patterns
    DIFFUSION = 32,    // delta-SPH density diffusion in the continuity rate (sphgrid_diffusion.h)
    NRATE_TERMS = 64,  // the continuity rate's bit patterns
    SHIFTING = 64,     // particle shifting: a pass of its own (sphgrid_shifting.h)
    TRANSPORT = 128    // the transport velocity: sums of the force loop (sphgrid_transport.h)
  };
  // the terms of the continuity rate (it has no viscosity) and of the forces
  static constexpr int RATE_TERMS = WALL | VARIABLE_H | ONE_MASS | DIFFUSION;
  static constexpr int FORCE_TERMS = VISCOSITY | ARTIFICIAL | WALL | VARIABLE_H | ONE_MASS | TRANSPORT;
  // the force loop's bit patterns, TRANSPORT as bit 5 (force_index(), force_terms())
  static constexpr int NFORCE_TERMS = 2 * NTERMS;
  constexpr int force_index(int terms) { return (terms & (NTERMS - 1)) | ((terms & TRANSPORT) ? NTERMS : 0); }
  constexpr int force_terms(int index) { return (index & (NTERMS - 1)) | ((index & NTERMS) ? TRANSPORT : 0); }

  // what a deck switched on, as Term bits
  struct TermFlags {
    bool viscosity;     // a viscosity model is on and some type has mu > 0
    bool artificial;    // alpha or beta > 0
    bool walls;         // a wall model is on
    bool variable_h;    // more than one h
    bool one_mass;      // one mass and one viscosity for every particle
    bool diffusion;     // a density diffusion model is on (continuity density only)
    bool shifting;      // particle shifting is on
    bool transport;     // the transport velocity is on
  };
  inline int derive_terms(const TermFlags &f)
  {
    return (f.viscosity ? VISCOSITY : 0) | (f.artificial ? ARTIFICIAL : 0) | (f.walls ? WALL : 0) |
        (f.variable_h ? VARIABLE_H : 0) | (f.one_mass ? ONE_MASS : 0) | (f.diffusion ? DIFFUSION : 0) |
        (f.shifting ? SHIFTING : 0) | (f.transport ? TRANSPORT : 0);
  }

  namespace Detail {
    template <class FN, int... B> inline void dispatch_table(int bits, FN &fn, std::integer_sequence<int, B...>)
    {
      using Call = void (*)(FN &);
      static constexpr Call table[] = {[](FN &f) { f(std::integral_constant<int, B>{}); }...};
      table[bits](fn);
    }
  }    // namespace Detail

  // fn(std::integral_constant<int, bits>{}) for 0 <= bits < N: one table of
  // N calls, so that fn is instantiated once per bit pattern
  template <int N, class FN> inline void dispatch_bits(int bits, FN &&fn)
  {
    Detail::dispatch_table(bits, fn, std::make_integer_sequence<int, N>{});
  }

}    // namespace SPHGrid
}    // namespace LAMMPS_NS

#endif
