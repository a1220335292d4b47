#pragma once
// What one instantiation of the step sweep is compiled for (Variant: the contact law and the optional terms),
// and the compiler attributes the hot passes share. The sweeps: pair_sweep.hpp (particle-particle contacts),
// particle_pass.hpp (walls, then integrator.hpp's gravity and velocity Verlet), step_team.hpp (the thread team
// that runs them); variant_*.cpp instantiate them, and only variants.cpp's table picks among them.
#include "millsound/kernels/contact.hpp"

namespace millsound::kernels {

/// A kernel variant: the contact-law evaluator (contact.hpp, HertzMindlin) and the compile-time features of
/// one instantiation.
template <class ContactLawEvaluator, bool Rolling, bool Tangential, bool Damping, bool Poly, bool Events,
          bool WithLifters, bool Materials = false>
struct Variant {
  using Law = ContactLawEvaluator;
  static constexpr bool rolling_friction = Rolling;
  static constexpr bool tangential_history = Tangential;
  static constexpr bool damping = Damping;
  static constexpr bool polydisperse = Poly;
  static constexpr bool wall_events = Events;
  static constexpr bool lifters = WithLifters;
  static constexpr bool materials = Materials;  // per-particle material index: a law per material pair (always Poly)
  static_assert(!Materials || Poly, "per-particle materials need the per-particle mass arrays");
};

/// The contact of variant V: V::Law with V's terms.
template <class V>
[[gnu::always_inline]] inline ContactResult evaluate_contact(const typename V::Law::Params& law, const ContactGeometry& g, Vec3& history,
                                      double dt_s) {
  return V::Law::template evaluate<V::rolling_friction, V::tangential_history, V::damping>(law, g, history, dt_s);
}

/// What a particle pass does after the forces: setup (forces of the current state only), finish (closing
/// kick), finish_and_start_next (closing kick, then the next step's opening kick and drift).
enum class PassMode { setup, finish, finish_and_start_next };

// The hot passes are compiled twice in a portable build: baseline x86-64 and x86-64-v3 (AVX2), picked once at
// load time by the CPU (GCC function multiversioning, an ifunc). Kernels build with -ffp-contract=off, so the
// AVX2 clone performs the very same IEEE operations lane by lane: results are bitwise identical on either
// path. Builds that already target AVX2 (MILLSOUND_NATIVE) or compilers without template clones (clang) get
// one copy.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
#define MILLSOUND_HOT_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define MILLSOUND_HOT_CLONES
#endif
// A helper of a hot pass, always inlined into it, so that it is compiled into each of the pass's clones.
#define MILLSOUND_HOT_INLINE [[gnu::always_inline]] inline
// "these loop iterations do not alias": the kernel arrays are distinct, which the compiler cannot prove
#if defined(__clang__)
#define MILLSOUND_IVDEP _Pragma("clang loop vectorize(assume_safety)")
#else
#define MILLSOUND_IVDEP _Pragma("GCC ivdep")
#endif

}  // namespace millsound::kernels
