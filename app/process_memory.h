#pragma once

/// @file
/// Process-wide allocator settings for the `vfas` executables (the CLI and the benchmarks).

namespace vfas::app {

/// Keeps freed memory in the process instead of returning it to the OS at once. Mesa's
/// llvmpipe frees and reallocates several MB every frame, and libtorch large tensors every
/// batch; on virtual machines first touching returned memory again is very slow (rendering
/// ran at ~50 instead of >100 frames/s). Call once, first thing in main().
void KeepFreedMemoryInProcess();

}  // namespace vfas::app
