// cycletime: how long each part of the cycle takes, measured on Timer5
// (free-running at clock / 8: 0.5 us, 8 CPU cycles per tick, wraps every
// 32.8 ms, longer than any part may take). In: start/stop tick pairs. Out:
// the worst time of each part since the last report, in CPU cycles.
#pragma once
#include <avr/io.h>
#include <stdint.h>

#define CPU_CYCLES_PER_TICK 8

enum CyclePart : uint8_t {
  PART_RX,      // reading and applying what the topside sent
  PART_IMU,     // the I2C read of one sample
  PART_TX,      // queuing SERVO_OUTPUT_RAW and SCALED_IMU
  PART_SAMPLE,  // the whole control cycle: outputs noted, IMU read, sent
  PART_IMU_SERVICE,  // the IMU's upkeep in a spare pass (probe, recovery)
  PART_DEPTH,        // one step of the depth sensor's driver
  PART_COUNT,
};

void cycle_begin();
static inline uint16_t cycle_ticks() { return TCNT5; }
void cycle_record(CyclePart part, uint16_t start_ticks, uint16_t end_ticks);
// The worst time since the last call, in CPU cycles; starts over.
uint32_t cycle_take_max_cpu_cycles(CyclePart part);
