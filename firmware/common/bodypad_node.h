/*
 * Helpers shared by the sensor node, the Wi-Fi node and the receiver, kept out of the Arduino
 * sketches so the host tests can run them: what a node sends and when (PROTOCOL.md sections 3
 * and 7), battery voltage from an ADC divider, radio addressing per sensor group, and what a
 * receiver writes for one radio payload (PROTOCOL.md section 5).
 *
 * Portable C99, no malloc, no globals: a node's whole state is its bp_node_t.
 */
#ifndef BODYPAD_NODE_H
#define BODYPAD_NODE_H

#include <stddef.h>
#include <stdint.h>

#include "bodypad_protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

/* PROTOCOL.md section 3: HELLO at power-up then every 2 s; STATUS about once a second. */
#define BP_NODE_HELLO_PERIOD_MS 2000u
#define BP_NODE_STATUS_PERIOD_MS 1000u

typedef struct {
    bp_hello_t hello;         /* the configuration this node announces */
    uint16_t next_seq;        /* seq of the next sample taken (section 7) */
    uint32_t dropped_samples; /* taken but not sent, cumulative since boot (STATUS) */
    uint32_t boot_ms;         /* millis() at bp_node_init: uptime is counted from here */
    uint32_t last_hello_ms;
    uint32_t last_status_ms;
    uint8_t hello_sent;       /* 0 until the first HELLO went out */
} bp_node_t;

/* What a STATUS reports besides the counters the node keeps itself. */
typedef struct {
    uint16_t battery_mv;      /* BP_BATTERY_MV_UNKNOWN when not measured */
    uint8_t battery_pct;      /* BP_BATTERY_PCT_UNKNOWN when not known */
    int8_t rssi_dbm;          /* BP_RSSI_UNKNOWN: the nRF24L01+ has no RSSI, only a -64 dBm detector */
    int16_t temperature_cdeg; /* BP_TEMPERATURE_UNKNOWN when not read */
} bp_node_health_t;

void bp_node_init(bp_node_t *node, const bp_hello_t *hello, uint32_t now_ms);

/* Build the wire frame of one IMU sample (SAMPLE, or SAMPLE_MAG when the HELLO flags say the node
 * has a magnetometer; `mag` may then be NULL for zeros) and advance seq. Returns the frame length
 * (at most BP_MAX_WIRE_FRAME), 0 if `cap` is too small. */
size_t bp_node_sample_frame(bp_node_t *node, uint32_t t_device_us, const int16_t acc[3],
                            const int16_t gyr[3], const int16_t mag[3], uint8_t *out, size_t cap);

/* A sample frame built by bp_node_sample_frame could not be sent (radio gave up): count it. */
void bp_node_send_failed(bp_node_t *node);

/* The IMU produced `missed` samples the node never read (it was busy): advance seq past them so
 * the host sees the gap (section 7), and count them as dropped. */
void bp_node_missed(bp_node_t *node, uint16_t missed);

/* The periodic frame due at `now_ms` (HELLO first, then STATUS), or 0 when none is. Call it every
 * loop; it returns at most one frame per call. `health` may be NULL (all unknown). */
size_t bp_node_periodic_frame(bp_node_t *node, uint32_t now_ms, const bp_node_health_t *health,
                              uint8_t *out, size_t cap);

/* ---- Battery --------------------------------------------------------------------------------
 * A divider r_top (battery +) / r_bottom (to ground) feeds the ADC pin:
 * V_bat = V_pin * (r_top + r_bottom) / r_bottom. */

/* From a raw ADC reading: V_pin = raw * vref_mv / adc_counts (adc_counts = 1024 for the
 * ATmega328P's 10-bit ADC, datasheet section 24.7 "ADC Conversion Result"). */
uint16_t bp_battery_mv_from_adc(uint16_t raw, uint16_t adc_counts, uint16_t vref_mv, uint32_t r_top_ohm,
                                uint32_t r_bottom_ohm);
/* From a pin voltage already in mV (e.g. the ESP32's calibrated analogReadMilliVolts()). */
uint16_t bp_battery_mv_from_pin_mv(uint32_t pin_mv, uint32_t r_top_ohm, uint32_t r_bottom_ohm);
/* Rough state of charge of one Li-ion/LiPo cell at light load, by piecewise-linear interpolation of
 * a typical open-circuit curve (3.30 V = 0 %, 4.20 V = 100 %). 0 mV gives BP_BATTERY_PCT_UNKNOWN. */
uint8_t bp_battery_pct_lipo(uint16_t mv);

/* ---- Radio addressing (nRF24L01+ MultiCeiver) ---------------------------------------------
 * One radio channel per sensor group, one receiver radio per group (the paper's layout, §III-A),
 * up to 6 senders per radio on pipes 0-5. Pipes 1-5 of one radio share the four most significant
 * address bytes and differ in the least significant one (nRF24L01+ Product Specification v1.0,
 * section 7.6 "MultiCeiver"), so the address is {0xC1 + pipe, '0' + group, 'b', 'p', 'd'}, least
 * significant byte first as the RF24 library takes it. 0xC1..0xC6 avoid the 0x55/0xAA patterns
 * that look like the preamble (section 7.3.2). */
#define BP_RADIO_ADDRESS_WIDTH 5u
#define BP_RADIO_PIPES 6u
void bp_radio_address(uint8_t group, uint8_t pipe, uint8_t address[BP_RADIO_ADDRESS_WIDTH]);

/* ---- Receiver ---------------------------------------------------------------------------------
 * PROTOCOL.md section 5: a radio payload is one encoded frame followed by 0x00 and is forwarded
 * unchanged. When a payload does not end in 0x00 (a sender that does not follow the protocol), one
 * 0x00 is appended so it cannot run into the next payload, which may come from another radio;
 * extra delimiters are idle fill (section 2). Returns the bytes written to `out` (0 for an empty
 * payload or when `cap` < len + 1). */
size_t bp_relay_payload(const uint8_t *payload, size_t len, uint8_t *out, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* BODYPAD_NODE_H */
