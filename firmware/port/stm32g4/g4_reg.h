/*
 * g4_reg.h — how the STM32G474 drivers touch peripheral registers.
 *
 * Every driver takes the base pointer of its peripheral as a parameter (the register structs in
 * g4_*.h, laid out as RM0440 says), and reads and writes registers only through G4_RD / G4_WR.
 * On the part these are plain volatile accesses. The host-side tests (tests/g4/) build the same
 * driver sources with -DG4_REG_MODEL: the struct then lives in host memory and every access
 * goes through the register model (tests/g4/g4_model.c), which records the write sequence and
 * emulates the status bits the drivers wait on (INIT/CCE acknowledgement, BSY, RDY flags...).
 *
 * Message RAM (FDCAN) and the flash array are memory, not registers: G4_MEM_WR / G4_MEM_RD.
 * Flash programming writes are special (they start an operation): G4_FLASH_WR goes through
 * the model too.
 */
#ifndef SCARA_G4_REG_H
#define SCARA_G4_REG_H

#include <stdint.h>

#ifdef G4_REG_MODEL
void g4_model_write(volatile uint32_t *reg, uint32_t value);
uint32_t g4_model_read(const volatile uint32_t *reg);
#define G4_WR(reg, v) g4_model_write(&(reg), (uint32_t)(v))
#define G4_RD(reg) g4_model_read(&(reg))
#define G4_FLASH_WR(addr, v) g4_model_write((addr), (uint32_t)(v))
#else
#define G4_WR(reg, v) ((reg) = (uint32_t)(v))
#define G4_RD(reg) (reg)
#define G4_FLASH_WR(addr, v) (*(addr) = (uint32_t)(v))
#endif
#define G4_MEM_WR(p, v) (*(p) = (uint32_t)(v))
#define G4_MEM_RD(p) (*(p))

/* read-modify-write helpers (not atomic: the drivers call them with the peripheral's owner
 * being the only writer, interrupts included) */
#define G4_SET(reg, bits) G4_WR(reg, G4_RD(reg) | (uint32_t)(bits))
#define G4_CLR(reg, bits) G4_WR(reg, G4_RD(reg) & ~(uint32_t)(bits))

/* Every wait on a hardware flag is bounded by this many register reads (far more than any
 * RM0440 timing: HSE start-up ≤ 2 ms at ≥ 2 cycles a read is < 0.5 M reads at 170 MHz). A wait
 * that runs out returns the driver's *_TIMEOUT error naming the flag. */
#ifndef G4_WAIT_READS
#define G4_WAIT_READS 1000000U
#endif
/* The flash's BSY waits get 16 times that: a page erase takes up to 40 ms (datasheet
 * t_ERASE max), and 1 M reads of FLASH_SR at 170 MHz are only ≈ 12–30 ms; 16 M reads are
 * ≥ 190 ms. */
#define G4_FLASH_WAIT_READS (16U * G4_WAIT_READS)

#endif /* SCARA_G4_REG_H */
