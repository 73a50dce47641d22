/*
 * Host-only text form of a packet, the field syntax of tests/vectors/frames.txt:
 *
 *   HELLO sensor_id=1 imu_model=1 acc_range_g=16 gyr_range_dps=2000 mag_range_uT=0 odr_hz=200
 *         firmware=1.2.3 uid=305419896 has_mag=0
 *   SAMPLE sensor_id=2 seq=1 t_device_us=5000 acc=0,0,2048 gyr=1,-1,0
 *   SAMPLE_MAG ... mag=-300,1200,-4500
 *   STATUS sensor_id=3 battery_mv=3921 battery_pct=87 rssi_dbm=-58 dropped_samples=12
 *          uptime_ms=3600000 temperature_cdeg=2675
 *
 * (one line each). Every field of the type must be given exactly once; values must fit the
 * field's type. HELLO also takes an optional flags=N (all flag bits; has_mag sets bit 0).
 * Used by the C tests and by the c_encode / c_decode helpers of the Python round trip.
 */
#ifndef BODYPAD_PACKET_TEXT_H
#define BODYPAD_PACKET_TEXT_H

#include <stddef.h>

#include "bodypad_protocol.h"

/* Parse tokens "TYPE key=value ..." (whitespace separated) into *out. Returns 0 on success, -1
 * with a message in err otherwise. */
int bp_text_parse(const char *line, bp_packet_t *out, char *err, size_t err_cap);

/* Write the text form of a packet (no newline). Returns the length, or -1 when cap is too small. */
int bp_text_format(const bp_packet_t *packet, char *buf, size_t cap);

/* Field-by-field equality of two packets (the unused union bytes are ignored). */
int bp_packet_equal(const bp_packet_t *a, const bp_packet_t *b);

/* Name of a packet type ("HELLO", ...), NULL if unknown. */
const char *bp_type_name(unsigned type);

/* Hex string (no separators, any case) to bytes. Returns the byte count or -1. */
long bp_hex_decode(const char *hex, unsigned char *out, size_t cap);

#endif
