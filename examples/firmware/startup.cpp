// SPDX-License-Identifier: BSD-3-Clause
// Minimal Cortex-M4F startup for QEMU's mps2-an386: vector table, FPU enable before any compiled code runs,
// .data copy, .bss zeroing, C++ constructors, main, and exit through semihosting.
#include <cstdint>

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int fw_main();
void Reset_Handler();
void Default_Handler();
void start_c();
int semihost(int op, const void* arg);
}

// ARM semihosting: r0 = operation, r1 = argument block; bkpt 0xAB traps to the debugger (QEMU here).
extern "C" __attribute__((noinline)) int semihost(int op, const void* arg) {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

extern "C" void Default_Handler() {
  const std::uint32_t block[2] = {0x20024u /* ADP_Stopped_InternalError */, 3u};
  semihost(0x20, block);  // SYS_EXIT_EXTENDED
  for (;;) {
  }
}

extern "C" void start_c() {
  std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int rc = fw_main();
  const std::uint32_t block[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, std::uint32_t(rc)};
  semihost(0x20, block);
  for (;;) {
  }
}

// Enable CP10/CP11 (the FPU) in CPACR before any compiled C++ runs: with -mfloat-abi=hard the compiler may use
// s-registers anywhere, and QEMU resets CPACR to 0 like the hardware.
extern "C" __attribute__((naked)) void Reset_Handler() {
  asm volatile(
      "ldr r0, =0xE000ED88\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "b start_c\n");
}

__attribute__((section(".isr_vector"), used)) void (*const g_vectors[16])() = {reinterpret_cast<void (*)()>(&_estack),
                                                                               Reset_Handler,
                                                                               Default_Handler,
                                                                               Default_Handler,
                                                                               Default_Handler,
                                                                               Default_Handler,
                                                                               Default_Handler,
                                                                               nullptr,
                                                                               nullptr,
                                                                               nullptr,
                                                                               nullptr,
                                                                               Default_Handler,
                                                                               Default_Handler,
                                                                               nullptr,
                                                                               Default_Handler,
                                                                               Default_Handler};
