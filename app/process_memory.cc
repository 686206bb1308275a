#include "app/process_memory.h"

#include <malloc.h>

namespace vfas::app {

void KeepFreedMemoryInProcess() {
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
}

}  // namespace vfas::app
