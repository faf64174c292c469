// Heap settings for the command-line process (not the library: a host application owns its
// heap). Loading a glTF through tinygltf makes tens of thousands of small allocations, and on
// the virtual machines pipelines run on a page fault costs microseconds: a small rig's clean
// spent a fifth of its time faulting in fresh 4 KiB heap pages. tune_heap() grows the heap in
// 32 MiB steps and advises its first step for transparent huge pages (the kernel's "madvise"
// mode, Debian's default), which cuts a small rig's page faults about fivefold. It changes
// where memory comes from, never what the program computes.
#pragma once

namespace rotclean::cli {

// Call first in main(), before the first large allocation. A no-op off glibc/Linux.
void tune_heap();

}  // namespace rotclean::cli
