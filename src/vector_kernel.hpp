// ROTCLEAN_VECTOR_KERNEL marks a loop kernel for GCC's vectorizer on x86-64: an AVX2 clone
// chosen at load time (target_clones; AVX2 has no FMA, so every clone rounds identically and
// output bytes do not depend on the CPU), the dynamic cost model (-O2's "very cheap" one skips
// loops of unknown trip count). A file whose kernels take square roots is also compiled with
// -fno-math-errno (CMakeLists.txt): the roots are never of negative numbers, and the errno call
// GCC otherwise keeps blocks vectorization (the optimize attribute cannot turn it off).
// Elsewhere the macro is empty and the kernels are plain scalar loops with the same results.
// ThreadSanitizer builds get it empty too: target_clones' resolvers run before the TSan runtime
// is up, and the process dies at load time.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_THREAD__)
#define ROTCLEAN_VECTOR_KERNEL \
  __attribute__((target_clones("avx2", "default"), optimize("vect-cost-model=dynamic")))
// ROTCLEAN_NO_TREE_PRE, beside it on a kernel whose iterations share a value (key k + 1 of one
// is key k of the next): PRE would carry it from one iteration into the next, a dependence that
// keeps the loop scalar.
#define ROTCLEAN_NO_TREE_PRE __attribute__((optimize("no-tree-pre")))
#else
#define ROTCLEAN_VECTOR_KERNEL
#define ROTCLEAN_NO_TREE_PRE
#endif
