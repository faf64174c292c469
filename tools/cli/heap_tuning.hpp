// Heap settings for the command-line process (not the library: a host application owns its
// heap). Loading a glTF through tinygltf makes tens of thousands of small allocations, and on
// the virtual machines pipelines run on a page fault costs microseconds: a small rig's clean
// spent a fifth of its time faulting in fresh 4 KiB heap pages, and a ten-minute clip's clean
// nearly half of its time faulting in the fresh mappings glibc gives blocks above its mmap
// threshold (each track's source curve, built again at every tolerance). tune_heap() grows the
// heap in 32 MiB steps, advises the first step for transparent huge pages (the kernel's
// "madvise" mode, Debian's default) and serves blocks up to 64 MiB from the heap, where a freed
// block is reused. It changes where memory comes from, never what the program computes.
#pragma once

namespace rotclean::cli {

// Call first in main(), before the first large allocation. A no-op off glibc/Linux.
void tune_heap();

}  // namespace rotclean::cli
