/* Node-side helpers (see bodypad_node.h). Portable C99, no malloc, no globals. */
#include "bodypad_node.h"

#include <string.h>

void bp_node_init(bp_node_t *node, const bp_hello_t *hello, uint32_t now_ms)
{
    memset(node, 0, sizeof *node);
    node->hello = *hello;
    node->boot_ms = now_ms;
    node->last_hello_ms = now_ms;
    node->last_status_ms = now_ms;
}

size_t bp_node_sample_frame(bp_node_t *node, uint32_t t_device_us, const int16_t acc[3],
                            const int16_t gyr[3], const int16_t mag[3], uint8_t *out, size_t cap)
{
    bp_packet_t packet;
    unsigned axis;
    size_t n;
    memset(&packet, 0, sizeof packet);
    packet.type = (node->hello.flags & BP_HELLO_FLAG_HAS_MAG) ? BP_TYPE_SAMPLE_MAG : BP_TYPE_SAMPLE;
    packet.body.sample.sensor_id = node->hello.sensor_id;
    packet.body.sample.seq = node->next_seq;
    packet.body.sample.t_device_us = t_device_us;
    for (axis = 0; axis < 3u; ++axis) {
        packet.body.sample.acc[axis] = acc[axis];
        packet.body.sample.gyr[axis] = gyr[axis];
        packet.body.sample.mag[axis] = mag != NULL ? mag[axis] : 0;
    }
    n = bp_encode_wire(&packet, out, cap);
    /* seq counts samples taken (section 7), whether or not this one gets through. */
    node->next_seq = (uint16_t)(node->next_seq + 1u);
    if (n == 0u) {
        ++node->dropped_samples;
    }
    return n;
}

void bp_node_send_failed(bp_node_t *node)
{
    ++node->dropped_samples;
}

void bp_node_missed(bp_node_t *node, uint16_t missed)
{
    node->next_seq = (uint16_t)(node->next_seq + missed);
    node->dropped_samples += missed;
}

size_t bp_node_periodic_frame(bp_node_t *node, uint32_t now_ms, const bp_node_health_t *health,
                              uint8_t *out, size_t cap)
{
    bp_packet_t packet;
    size_t n;
    memset(&packet, 0, sizeof packet);
    /* Unsigned differences stay right across the 49.7-day millis() wrap. */
    if (!node->hello_sent || (uint32_t)(now_ms - node->last_hello_ms) >= BP_NODE_HELLO_PERIOD_MS) {
        packet.type = BP_TYPE_HELLO;
        packet.body.hello = node->hello;
        n = bp_encode_wire(&packet, out, cap);
        if (n != 0u) {
            node->hello_sent = 1;
            node->last_hello_ms = now_ms;
        }
        return n;
    }
    if ((uint32_t)(now_ms - node->last_status_ms) >= BP_NODE_STATUS_PERIOD_MS) {
        bp_status_t *st = &packet.body.status;
        packet.type = BP_TYPE_STATUS;
        st->sensor_id = node->hello.sensor_id;
        st->battery_mv = health ? health->battery_mv : (uint16_t)BP_BATTERY_MV_UNKNOWN;
        st->battery_pct = health ? health->battery_pct : (uint8_t)BP_BATTERY_PCT_UNKNOWN;
        st->rssi_dbm = health ? health->rssi_dbm : (int8_t)BP_RSSI_UNKNOWN;
        st->temperature_cdeg = health ? health->temperature_cdeg : (int16_t)BP_TEMPERATURE_UNKNOWN;
        st->dropped_samples = node->dropped_samples;
        st->uptime_ms = (uint32_t)(now_ms - node->boot_ms);
        n = bp_encode_wire(&packet, out, cap);
        if (n != 0u) {
            node->last_status_ms = now_ms;
        }
        return n;
    }
    return 0;
}

uint16_t bp_battery_mv_from_pin_mv(uint32_t pin_mv, uint32_t r_top_ohm, uint32_t r_bottom_ohm)
{
    uint64_t mv;
    if (r_bottom_ohm == 0u) {
        return BP_BATTERY_MV_UNKNOWN;
    }
    mv = ((uint64_t)pin_mv * ((uint64_t)r_top_ohm + r_bottom_ohm) + r_bottom_ohm / 2u) / r_bottom_ohm;
    return (uint16_t)(mv > 65535u ? 65535u : mv);
}

uint16_t bp_battery_mv_from_adc(uint16_t raw, uint16_t adc_counts, uint16_t vref_mv, uint32_t r_top_ohm,
                                uint32_t r_bottom_ohm)
{
    uint64_t num;
    uint64_t den;
    uint64_t mv;
    if (adc_counts == 0u || r_bottom_ohm == 0u) {
        return BP_BATTERY_MV_UNKNOWN;
    }
    num = (uint64_t)raw * vref_mv * ((uint64_t)r_top_ohm + r_bottom_ohm);
    den = (uint64_t)adc_counts * r_bottom_ohm;
    mv = (num + den / 2u) / den;
    return (uint16_t)(mv > 65535u ? 65535u : mv);
}

/* Typical single-cell LiPo open-circuit voltage against state of charge (light load); only a
 * guide: real curves depend on the cell, its age, temperature and the load. */
static const uint16_t lipo_mv[] = {3300, 3500, 3680, 3740, 3770, 3790, 3820, 3870, 3920, 3980, 4060, 4200};
static const uint8_t lipo_pct[] = {0, 3, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100};

uint8_t bp_battery_pct_lipo(uint16_t mv)
{
    size_t i;
    const size_t n = sizeof lipo_mv / sizeof lipo_mv[0];
    if (mv == BP_BATTERY_MV_UNKNOWN) {
        return BP_BATTERY_PCT_UNKNOWN;
    }
    if (mv <= lipo_mv[0]) {
        return 0;
    }
    if (mv >= lipo_mv[n - 1u]) {
        return 100;
    }
    for (i = 1; i < n; ++i) {
        if (mv < lipo_mv[i]) {
            uint32_t span_mv = (uint32_t)lipo_mv[i] - lipo_mv[i - 1u];
            uint32_t span_pct = (uint32_t)lipo_pct[i] - lipo_pct[i - 1u];
            uint32_t above = (uint32_t)mv - lipo_mv[i - 1u];
            return (uint8_t)(lipo_pct[i - 1u] + (above * span_pct + span_mv / 2u) / span_mv);
        }
    }
    return 100;
}

void bp_radio_address(uint8_t group, uint8_t pipe, uint8_t address[BP_RADIO_ADDRESS_WIDTH])
{
    address[0] = (uint8_t)(0xC1u + (pipe % BP_RADIO_PIPES));
    address[1] = (uint8_t)(0x30u + group); /* '0' + group */
    address[2] = (uint8_t)'b';
    address[3] = (uint8_t)'p';
    address[4] = (uint8_t)'d';
}

size_t bp_relay_payload(const uint8_t *payload, size_t len, uint8_t *out, size_t cap)
{
    size_t n = len;
    if (len == 0u || cap < len + 1u) {
        return 0;
    }
    memcpy(out, payload, len);
    if (payload[len - 1u] != 0u) {
        out[n++] = 0u;
    }
    return n;
}
