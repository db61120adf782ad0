/*
 * startup.c: the reset vector of QEMU's mps2-an386 (Cortex-M4F) for trace.c. It turns on the
 * FPU (the hard-float ABI passes doubles in its registers) and enters newlib's `_start`
 * (rdimon.specs: semihosting for stdio and exit). A fault reports itself over semihosting and
 * exits, so a crash ends the run instead of hanging it.
 */
#include <stdint.h>

extern void _start(void);
extern uint32_t __stack[];

static void semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
}

__attribute__((noreturn)) void fault_handler(void);
__attribute__((noreturn)) void fault_handler(void) {
    semihost(0x04u, "FAULT: the processor took an exception\n"); /* SYS_WRITE0 */
    semihost(0x18u, (const void *)0x20023u); /* SYS_EXIT, ADP_Stopped_RunTimeErrorUnknown */
    for (;;) {
    }
}

__attribute__((noreturn)) void reset_handler(void);
__attribute__((noreturn)) void reset_handler(void) {
    /* CPACR: full access to CP10 and CP11 (the FPU). */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    _start();
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)__stack,
    reset_handler,
    fault_handler, /* NMI */
    fault_handler, /* HardFault */
    fault_handler, /* MemManage */
    fault_handler, /* BusFault */
    fault_handler, /* UsageFault */
    0, 0, 0, 0,
    fault_handler, /* SVCall */
    fault_handler, /* DebugMonitor */
    0,
    fault_handler, /* PendSV */
    fault_handler, /* SysTick */
};
