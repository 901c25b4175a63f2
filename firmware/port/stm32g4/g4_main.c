/*
 * g4_main.c — the STM32G474 image: clocks, pins, FDCAN1, the ILC table from flash, the
 * watchdog, the TIM2 tick; then the tick interrupt runs the node (g4_node.h) and thread mode
 * writes the ILC table to flash when a repetition has ended.
 *
 *   TIM2 update  (t = 0)            g4_node_tick_start: SYNC k
 *   TIM2 CC1     (t = 600 µs)       g4_node_tick_step: RX → ctl_step → Drive_Command;
 *                                   drive enable pin; cycle count; IWDG refresh
 *   thread mode  (wfi loop)         after a repetition: serialise the ILC table and
 *                                   ilcstore_save it (bank 2, preempted by the tick)
 * docs/target-stm32g474.md has the whole picture.
 */
#include <stdint.h>

#include "ctl.h"
#include "g4_board.h"
#include "g4_clock.h"
#include "g4_core.h"
#include "g4_fault.h"
#include "g4_fdcan.h"
#include "g4_flash.h"
#include "g4_ilcstore.h"
#include "g4_iwdg.h"
#include "g4_node.h"
#include "g4_tim.h"
#include "ilc_persist.h"
#include "params_gen.h"

#define RCC ((rcc_regs_t *)RCC_BASE)
#define PWR ((pwr_regs_t *)PWR_BASE)
#define FLASHC ((flash_regs_t *)FLASH_R_BASE)
#define FDCAN1 ((fdcan_regs_t *)FDCAN1_BASE)
#define FDCAN1_MRAM ((uint32_t *)SRAMCAN_BASE)
#define TIM2 ((tim_regs_t *)TIM2_BASE)
#define IWDG ((iwdg_regs_t *)IWDG_BASE)
#define GPIOA ((gpio_regs_t *)GPIOA_BASE)
#define GPIOB ((gpio_regs_t *)GPIOB_BASE)

/* the larger of the two tables' images */
#define G4_ILC_IMAGE_MAX                                                                           \
    (ILC_PATH_PERSIST_MAX > ILC_PERSIST_MAX ? ILC_PATH_PERSIST_MAX : ILC_PERSIST_MAX)

/* What went wrong at start-up, for a debugger (the image has no console). */
typedef enum {
    G4_BOOT_OK = 0,
    G4_BOOT_CLOCK,  /* g4_clock_init failed: see clock */
    G4_BOOT_PARAMS, /* the parameter table's defaults were refused: see cfg_err */
    G4_BOOT_FDCAN,  /* fdcan_init failed: see can */
    G4_BOOT_IWDG,
    G4_BOOT_TIM,
} g4_boot_t;

/* State of the port (the port may keep globals; the core never does). */
typedef struct {
    g4_boot_t boot;
    g4_clock_status_t clock;
    fdcan_status_t can;
    fdcan_timing_t nominal, data;
    ctl_cfg_error_t cfg_err;
    params_t params;
    ctl_config_t cfg;
    ctl_outputs_t out;
    g4_node_t node;
    g4_fault_ctx_t fault;
    ilcstore_t store;
    ilcstore_result_t ilc_loaded;         /* the slot found at start */
    ilc_persist_result_t ilc_load;        /* the core's verdict on it */
    ilcstore_result_t ilc_saved;          /* the last save */
    volatile uint32_t ilc_save_due;       /* a repetition ended: save once its merge is done */
    ilc_persist_result_t ilc_persist_err; /* why the last serialisation failed */
    uint32_t ilc_saves, ilc_save_errors;
    volatile uint32_t ticks;
    uint32_t step_cycles, step_cycles_max; /* the step (RX → ctl_step → TX) in CPU cycles */
    uint32_t overruns;                     /* steps that ended after the next tick began */
    uint32_t fault_cfsr, fault_hfsr;       /* written by the fault entry */
} g4_port_t;

static g4_port_t g4;
static ctl_state_t ctl_state;
static uint8_t ilc_image[G4_ILC_IMAGE_MAX] __attribute__((aligned(8)));

/* the two ILC slots, placed by stm32g474.ld in bank 2 */
extern uint8_t _ilc_slot0[];
extern uint8_t _ilc_slot1[];
extern uint32_t _sstack[];
#define G4_ILC_FIRST_PAGE 84U
#define G4_ILC_SLOT_PAGES 22U

void g4_fault_entry(void)
{
    g4_irq_disable();
    (void)g4_fault_torque_off(&g4.fault);
    g4.fault_cfsr = G4_SCB_CFSR;
    g4.fault_hfsr = G4_SCB_HFSR;
    for (;;) { /* no watchdog refresh: reset within G4_IWDG_TICKS ticks */
    }
}

/* A 256-byte no-access MPU region at the bottom of the stack: an overflow faults (MemManage →
 * HardFault) instead of running into .data; the HardFault handler runs with the MPU off
 * (HFNMIENA = 0) and has the 256 bytes to stack its frame and torque off. */
static void stack_guard(void)
{
    G4_MPU_RNR = 0U;
    G4_MPU_RBAR = (uint32_t)(uintptr_t)_sstack;
    G4_MPU_RASR = (1U << 28) | (7U << 1) | 1U; /* XN, AP = 000 (no access), 2^(7+1) B */
    G4_MPU_CTRL = (1U << 2) | 1U;              /* PRIVDEFENA | ENABLE */
    G4_SCB_SHCSR |= (1U << 16) | (1U << 17) | (1U << 18);
    cm4_dsb();
    cm4_isb();
}

static void ilc_from_flash(void)
{
    g4.store =
        (ilcstore_t){.regs = FLASHC,
                     .slot = {_ilc_slot0, _ilc_slot1},
                     .bank = 2U,
                     .first_page = {G4_ILC_FIRST_PAGE, G4_ILC_FIRST_PAGE + G4_ILC_SLOT_PAGES},
                     .pages = G4_ILC_SLOT_PAGES};
    if (!g4.cfg.ilc_enable) {
        return;
    }
    g4.ilc_loaded = ilcstore_find(&g4.store);
    if (g4.ilc_loaded.code != ILCSTORE_OK) {
        return; /* empty: learning starts from zero */
    }
    /* the core validates the image against the configuration; on any error the table stays
     * empty (never half-loaded) */
    g4.ilc_load =
        (g4.cfg.ilc_index == (uint8_t)CTL_ILC_INDEX_PATH)
            ? ilc_path_persist_load(&g4.cfg.ilc_path, &ctl_state.ilc_path, g4.ilc_loaded.image,
                                    g4.ilc_loaded.len)
            : ilc_persist_load(&g4.cfg.ilc, &ctl_state.ilc, g4.ilc_loaded.image, g4.ilc_loaded.len);
}

/* Thread mode, after a repetition ended: once its end is merged into the tables
 * (ctl_ilc_committing false), serialise and write them. The tick keeps running meanwhile; the
 * tables do not change while the controller is idle, and the node gives no START while
 * node.hold_start is set, so the image is consistent. Serialising takes milliseconds (CRC-32
 * over up to 43 KB), which is why it is not done in the tick. */
static void ilc_save_if_due(void)
{
    if (!g4.ilc_save_due || ctl_ilc_committing(&g4.cfg, &ctl_state)) {
        return;
    }
    g4.ilc_save_due = 0U;
    size_t len = 0U;
    const ilc_persist_result_t r =
        (g4.cfg.ilc_index == (uint8_t)CTL_ILC_INDEX_PATH)
            ? ilc_path_persist_save(&g4.cfg.ilc_path, &ctl_state.ilc_path, ilc_image,
                                    sizeof ilc_image, &len)
            : ilc_persist_save(&g4.cfg.ilc, &ctl_state.ilc, ilc_image, sizeof ilc_image, &len);
    if (r.code == ILC_PERSIST_OK && len > 0U) {
        g4.ilc_saved = ilcstore_save(&g4.store, ilc_image, (uint32_t)len);
        if (g4.ilc_saved.code == ILCSTORE_OK) {
            g4.ilc_saves++;
        } else {
            g4.ilc_save_errors++;
        }
    } else {
        g4.ilc_persist_err = r;
        g4.ilc_save_errors++;
    }
    g4.node.hold_start = 0U;
}

void TIM2_IRQHandler(void)
{
    const uint32_t ev = tim_tick_events(TIM2);
    if ((ev & TIM_EV_TICK) != 0U) {
        g4_node_tick_start(&g4.node);
    }
    if ((ev & TIM_EV_DEADLINE) != 0U) {
        const uint32_t t0 = G4_DWT_CYCCNT;
        g4_node_tick_step(&g4.node, &g4.cfg, &ctl_state, &g4.out);
        /* bus-off: no command reaches the drives; their enable goes low at once (the
         * controller latches its stale-sample fault sup_stale_ticks later) */
        const int bus_off = (g4.node.health.flags & FDCAN_HEALTH_BUS_OFF) != 0U;
        gpio_write(GPIOB, G4_DRV_EN_PIN, g4.out.drive_enable != 0U && !bus_off);
        g4.step_cycles = G4_DWT_CYCCNT - t0;
        /* cppcheck takes the two reads of the (volatile) cycle counter as equal */
        // cppcheck-suppress unsignedLessThanZero
        if (g4.step_cycles > g4.step_cycles_max) {
            g4.step_cycles_max = g4.step_cycles;
        }
        g4.fault.alive = g4.node.last_alive;
        if (g4.node.rep_ended) {
            if (g4.cfg.ilc_enable) {
                g4.ilc_save_due = 1U;
            } else {
                g4.node.hold_start = 0U;
            }
        }
        if ((G4_RD(TIM2->SR) & TIM_SR_UIF) != 0U) {
            g4.overruns++; /* the next tick started before this step ended */
        }
        g4.ticks++;
        iwdg_refresh(IWDG);
    }
}

static void halt(g4_boot_t why)
{
    g4.boot = why;
    for (;;) { /* drives stay disabled (pin low); a debugger reads g4.boot */
        cm4_wfi();
    }
}

int main(void)
{
    /* the drives' enable first: low before anything else can go wrong */
    G4_SET(RCC->AHB2ENR, RCC_AHB2ENR_GPIOAEN | RCC_AHB2ENR_GPIOBEN);
    (void)G4_RD(RCC->AHB2ENR);
    gpio_output_low(GPIOB, G4_DRV_EN_PIN);
    g4.fault = (g4_fault_ctx_t){.en_port = GPIOB, .en_pin = G4_DRV_EN_PIN};
    stack_guard();
    G4_DEMCR |= 1U << 24; /* TRCENA: the DWT cycle counter for the step's timing */
    G4_DWT_CYCCNT = 0U;
    G4_DWT_CTRL |= 1U;

    const g4_clock_config_t ck = {.hse_hz = G4_HSE_HZ};
    g4.clock = g4_clock_init(RCC, PWR, FLASHC, &ck);
    if (g4.clock != G4_CLOCK_OK) {
        halt(G4_BOOT_CLOCK); /* no CAN timing without the crystal (HSI16 is ±1 %) */
    }
    G4_SET(RCC->APB1ENR1, RCC_APB1ENR1_TIM2EN | RCC_APB1ENR1_FDCANEN);
    (void)G4_RD(RCC->APB1ENR1);
    gpio_set_af(GPIOA, G4_CAN_RX_PIN, G4_CAN_AF);
    gpio_set_af(GPIOA, G4_CAN_TX_PIN, G4_CAN_AF);

    params_defaults(&g4.params);
    if (ctl_config_from_params(&g4.params, &g4.cfg, &g4.cfg_err) != 0) {
        halt(G4_BOOT_PARAMS);
    }
    ctl_init(&g4.cfg, &ctl_state);
    ilc_from_flash();

    /* the acceptance filters from the DBC: the sensor frames (every tick) into RX FIFO 0, the
     * heartbeats into RX FIFO 1 */
    uint16_t ids0[CANMSG_COUNT];
    uint16_t ids1[CANMSG_COUNT];
    const uint32_t n0 = g4_node_accept_ids(ids0, CANMSG_COUNT, 1);
    const uint32_t n1 = g4_node_accept_ids(ids1, CANMSG_COUNT, 0);
    const fdcan_config_t cc = {.kernel_hz = G4_SYSCLK_HZ,
                               .nominal_bps = CANMSG_BITRATE,
                               .data_bps = CANMSG_DATA_BITRATE,
                               .nominal_sp_pm = 800U,
                               .data_sp_pm = 750U,
                               .fifo0_ids = ids0,
                               .n_fifo0 = n0,
                               .fifo1_ids = ids1,
                               .n_fifo1 = n1};
    g4.can = fdcan_init(FDCAN1, FDCAN1_MRAM, &cc, &g4.nominal, &g4.data);
    if (g4.can != FDCAN_OK) {
        halt(G4_BOOT_FDCAN);
    }
    const uint32_t tick_us = (uint32_t)g4.params.tick_us;
    g4_node_init(&g4.node, FDCAN1, FDCAN1_MRAM, tick_us);
    g4.fault.can = FDCAN1;
    g4.fault.mram = FDCAN1_MRAM;

    if (iwdg_start(IWDG, G4_LSI_HZ, tick_us * G4_IWDG_TICKS) != IWDG_OK) {
        halt(G4_BOOT_IWDG);
    }
    if (tim_tick_start(TIM2, G4_SYSCLK_HZ, tick_us, tick_us * G4_DEADLINE_PERMILLE / 1000U) !=
        TIM_OK) {
        halt(G4_BOOT_TIM);
    }
    g4_nvic_enable(TIM2_IRQN, 0x40U);

    for (;;) {
        cm4_wfi();
        ilc_save_if_due();
    }
}
