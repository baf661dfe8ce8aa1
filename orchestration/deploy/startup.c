/* Start-up and semihosting of the deployed images on QEMU's MPS2 boards (mps2-an386 Cortex-M4F, mps2-an500
 * Cortex-M7; tcpa_fmi.orchestration.deploy.target).  The reset handler enables the FPU (CPACR, CP10 and CP11 full
 * access) before any FPU instruction runs, zeroes .bss and calls main; main's return value is the exit code,
 * passed to the host through semihosting SYS_EXIT_EXTENDED.  Output: semihosting SYS_WRITE0, buffered. */
#include <stddef.h>
#include <stdint.h>

#include "semihost.h"

extern uint32_t __bss_start__, __bss_end__, __stack_top__;
int main(void);

static int semihost(int op, void *arg) {
    register int r0 __asm__("r0") = op;
    register void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static char out_buf[2048];
static size_t out_len;

void semihost_flush(void) {
    if (!out_len) return;
    out_buf[out_len] = '\0';
    semihost(0x04, out_buf); /* SYS_WRITE0 */
    out_len = 0;
}

void semihost_puts(const char *s) {
    while (*s) {
        if (out_len == sizeof(out_buf) - 1) semihost_flush();
        out_buf[out_len++] = *s++;
    }
}

void semihost_hex64(uint64_t x) {
    static const char digits[] = "0123456789abcdef";
    char text[17];
    int i;
    for (i = 15; i >= 0; i--, x >>= 4) text[i] = digits[x & 0xF];
    text[16] = '\0';
    semihost_puts(text);
}

void semihost_exit(int code) {
    uint32_t block[2] = {0x20026, (uint32_t)code}; /* ADP_Stopped_ApplicationExit, the exit code */
    semihost_flush();
    semihost(0x20, block); /* SYS_EXIT_EXTENDED */
    for (;;) {
    }
}

void c_start(void) {
    uint32_t *p;
    for (p = &__bss_start__; p < &__bss_end__; p++) *p = 0;
    semihost_exit(main());
}

/* No FPU instruction before the two writes: naked, integer registers only. */
__attribute__((naked, noreturn)) void reset_handler(void) {
    __asm__ volatile("ldr r0, =0xE000ED88\n"   /* CPACR */
                     "ldr r1, [r0]\n"
                     "orr r1, r1, #(0xF << 20)\n"
                     "str r1, [r0]\n"
                     "dsb\n"
                     "isb\n"
                     "bl c_start\n"
                     "b .\n");
}

static void fault_handler(void) { semihost_puts("fault\n"); semihost_exit(99); }

__attribute__((section(".vectors"), used)) static const void *const VECTORS[16] = {
    &__stack_top__, (const void *)reset_handler, (const void *)fault_handler, (const void *)fault_handler,
    (const void *)fault_handler, (const void *)fault_handler, (const void *)fault_handler,
};
