// SPDX-License-Identifier: BSD-3-Clause
// Deliberate defects, one per argument: "race" (a data race), "overflow" (a heap buffer overflow), "shift" (signed
// overflow, undefined behaviour), "misaligned" (a load through a misaligned pointer: UBSan's alignment check, which
// the targets that are not GoogleTest programs keep, COOPKIN_SANITIZE_TEST_EXCLUDE). Sanitized builds register the
// matching mode as a test that must fail (WILL_FAIL): it proves the sanitizer is active and that a report fails the
// test, so a clean suite means something.
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

namespace {
int counter = 0;  // written by two threads without synchronisation
}

int main(int argc, char** argv) {
  const char* mode = argc > 1 ? argv[1] : "";
  if (std::strcmp(mode, "race") == 0) {
    std::thread a([] {
      for (int i = 0; i < 1000; ++i) ++counter;
    });
    std::thread b([] {
      for (int i = 0; i < 1000; ++i) ++counter;
    });
    a.join();
    b.join();
    std::printf("counter = %d\n", counter);
  } else if (std::strcmp(mode, "overflow") == 0) {
    std::vector<int> v(static_cast<std::size_t>(argc) + 3);
    int* p = v.data();
    std::printf("%d\n", p[argc + 3]);  // one past the end
  } else if (std::strcmp(mode, "shift") == 0) {
    volatile int big = 0x7fffffff;
    const int x = big + argc;  // signed overflow
    std::printf("%d\n", x);
  } else if (std::strcmp(mode, "misaligned") == 0) {
    alignas(8) unsigned char bytes[16] = {};
    bytes[argc] = 1;
    const double* d = reinterpret_cast<const double*>(bytes + argc);  // argc = 2: misaligned by 2 bytes
    std::printf("%g\n", *d);
  } else {
    std::printf("usage: sanitizer_selfcheck race|overflow|shift|misaligned\n");
    return 2;
  }
  return 0;
}
