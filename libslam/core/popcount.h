#pragma once
// Marks a function that is almost all popcounts: on x86-64 it is compiled twice, with and without
// the POPCNT instruction, and the loader picks the one the CPU runs (GCC/Clang function
// multiversioning). The default build targets plain x86-64, where a popcount is a call into
// libgcc of a dozen instructions; measured 5x faster vocabulary lookups (docs/BENCHMARKS.md,
// "Place recognition"). Not in sanitizer builds: the loader runs a clone's resolver before the
// sanitizer's runtime is up, and the instrumented resolver crashes every program at start
// (tools/sanitize.sh).
#if defined(__x86_64__) && defined(__linux__) && !defined(__SANITIZE_THREAD__) && !defined(__SANITIZE_ADDRESS__)
#define SP_POPCOUNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define SP_POPCOUNT_CLONES
#endif
