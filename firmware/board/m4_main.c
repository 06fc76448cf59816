/* Minimal Cortex-M4F image of the flight core: startup (vector table, .data/.bss init,
 * FPU enable) and a main that runs the 1 kHz step with placeholder sensor input. It
 * exists to prove the core builds and links for the STM32F405 without heap, stdio or
 * an OS, and to measure its flash/RAM size; a real board main would feed the drivers
 * and the radio in the same way the SITL does. */
#include <stdint.h>

#include "fc_core.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void Reset_Handler(void);
void Default_Handler(void);

static fc_core core; /* in .bss: the whole core state */
volatile uint32_t fc_m4_sink;

void Default_Handler(void) {
    for (;;) {
    }
}

void Reset_Handler(void) {
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; dst++) {
        *dst = 0;
    }
    /* CPACR: full access to CP10 and CP11 (the FPU) */
    *(volatile uint32_t *)0xE000ED88u |= (0xFu << 20);
    __asm volatile("dsb\n isb");
    (void)main();
    Default_Handler();
}

__attribute__((section(".isr_vector"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_estack), Reset_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, 0, 0, 0, 0,
    Default_Handler, Default_Handler, 0, Default_Handler, Default_Handler};

int main(void) {
    fc_core_init(&core, fc_params_crazyflie2());
    uint64_t t = 0;
    fc_core_arm(&core, t);
    fc_core_takeoff(&core, t, 1.0f, 2.0f);
    for (;;) {
        t += 1000;
        fc_core_feed_imu(&core, t, fc_vec3_make(0.0f, 0.0f, 0.0f), fc_vec3_make(0.0f, 0.0f, 9.81f));
        if ((t / 1000u) % 10u == 0u) {
            fc_core_feed_uwb_toa(&core, t, fc_vec3_make(1.5f, 0.0f, 3.0f), 2.0f, 0.0f);
            fc_core_feed_laser(&core, t, 1.0f);
            fc_core_feed_flow(&core, t, 0.5f, 0.5f, 0.01f);
        }
        fc_core_heartbeat(&core, t);
        fc_core_tick(&core, t);
        fc_m4_sink = (uint32_t)(fc_core_motors(&core)->pwm[0] * 1000.0f);
    }
}
