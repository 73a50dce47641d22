/*
 * bodypad wire protocol v1, portable C99 core (spec: firmware/PROTOCOL.md).
 *
 * The same files build for the sensor nodes and receivers (Arduino / PlatformIO) and for the
 * host tests (gcc). No malloc, no globals: every piece of state lives in a struct the caller
 * owns (bp_decoder_t). Every multi-byte field is written and read byte by byte, little-endian
 * (PROTOCOL.md section 1); a C struct is never copied to the wire.
 */
#ifndef BODYPAD_PROTOCOL_H
#define BODYPAD_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Frame layout (PROTOCOL.md sections 1, 3, 4, 5) ------------------------------------- */

#define BP_PROTOCOL_VERSION 1u

#define BP_TYPE_HELLO 0x01u
#define BP_TYPE_SAMPLE 0x10u
#define BP_TYPE_SAMPLE_MAG 0x11u
#define BP_TYPE_STATUS 0x20u

#define BP_HEADER_SIZE 2u /* version, type */
#define BP_CRC_SIZE 2u

#define BP_HELLO_BODY_SIZE 17u
#define BP_SAMPLE_BODY_SIZE 19u
#define BP_SAMPLE_MAG_BODY_SIZE 25u
#define BP_STATUS_BODY_SIZE 15u

/* Largest raw frame of any known type (SAMPLE_MAG: 2 + 25 + 2). */
#define BP_MAX_RAW_FRAME 29u
/* Largest frame on the wire: COBS adds one byte below 254, plus the 0x00 delimiter. */
#define BP_MAX_WIRE_FRAME (BP_MAX_RAW_FRAME + 2u)
/* One nRF24L01 payload (PROTOCOL.md section 5); every wire frame fits in one. */
#define BP_RADIO_PAYLOAD_MAX 32u
/* A reader treats a piece longer than this as garbage (PROTOCOL.md section 2). */
#define BP_MAX_ENCODED_FRAME 255u
/* Known encoded (COBS, no delimiter) lengths, tried when recovering a frame from the tail of a
 * rejected piece (PROTOCOL.md sections 2 and 5). Longest first, as the Python Framer does. */
#define BP_KNOWN_ENCODED_SIZES_COUNT 4u
extern const uint8_t bp_known_encoded_sizes[BP_KNOWN_ENCODED_SIZES_COUNT];

/* HELLO flags (PROTOCOL.md section 4). */
#define BP_HELLO_FLAG_HAS_MAG 0x01u

/* IMU model ids announced in HELLO (never reused). */
#define BP_IMU_UNKNOWN 0u
#define BP_IMU_MPU6050 1u
#define BP_IMU_MPU6500 2u
#define BP_IMU_MPU9250 3u
#define BP_IMU_ICM20948 4u
#define BP_IMU_BMI160 5u
#define BP_IMU_LSM6DSOX 6u
#define BP_IMU_ICM42688P 7u
#define BP_IMU_BMI270 8u
#define BP_IMU_SIMULATED 200u
#define BP_IMU_IMPORTED 201u

/* "Unknown" markers of STATUS (PROTOCOL.md section 4). */
#define BP_BATTERY_MV_UNKNOWN 0u
#define BP_BATTERY_PCT_UNKNOWN 255u
#define BP_RSSI_UNKNOWN 127
#define BP_TEMPERATURE_UNKNOWN (-32768)

/* ---- Packets ----------------------------------------------------------------------------- */

typedef struct {
    uint8_t sensor_id;     /* 0-254; 255 reserved */
    uint8_t imu_model;     /* BP_IMU_* */
    uint8_t acc_range_g;   /* +-g full scale */
    uint8_t flags;         /* BP_HELLO_FLAG_* */
    uint16_t gyr_range_dps;
    uint16_t mag_range_uT; /* 0 when there is no magnetometer */
    uint16_t odr_hz;
    uint8_t fw_major;
    uint8_t fw_minor;
    uint8_t fw_patch;
    uint32_t uid;
} bp_hello_t;

/* SAMPLE and SAMPLE_MAG share this struct; `mag` is used only for BP_TYPE_SAMPLE_MAG. */
typedef struct {
    uint8_t sensor_id;
    uint16_t seq;
    uint32_t t_device_us;
    int16_t acc[3]; /* counts, sensor frame */
    int16_t gyr[3];
    int16_t mag[3]; /* counts, already in the accelerometer/gyroscope axes */
} bp_sample_t;

typedef struct {
    uint8_t sensor_id;
    uint16_t battery_mv;      /* 0 = unknown */
    uint8_t battery_pct;      /* 255 = unknown */
    int8_t rssi_dbm;          /* 127 = unknown */
    uint32_t dropped_samples; /* cumulative since boot */
    uint32_t uptime_ms;
    int16_t temperature_cdeg; /* 0.01 degC; -32768 = unknown */
} bp_status_t;

typedef struct {
    uint8_t type; /* BP_TYPE_* */
    union {
        bp_hello_t hello;
        bp_sample_t sample; /* BP_TYPE_SAMPLE and BP_TYPE_SAMPLE_MAG */
        bp_status_t status;
    } body;
} bp_packet_t;

/* Results of the decoders; each rejection names the counter it increments. */
typedef enum {
    BP_OK = 0,
    BP_ERR_COBS = 1,         /* cobs_errors: malformed COBS */
    BP_ERR_LENGTH = 2,       /* length_errors: shorter than 4 bytes, or body size wrong for type */
    BP_ERR_CRC = 3,          /* crc_errors */
    BP_ERR_VERSION = 4,      /* version_errors */
    BP_ERR_UNKNOWN_TYPE = 5, /* unknown_types: good CRC, type id not known (a newer sender) */
    BP_ERR_BUFFER = 6        /* caller's output buffer too small (never a stream error) */
} bp_result_t;

/* The counter name a result increments, as used by the Python Framer and bad_frames.txt. */
const char *bp_result_counter(bp_result_t result);

/* ---- CRC-16/CCITT-FALSE (PROTOCOL.md section 1) ------------------------------------------- */

#define BP_CRC16_INIT 0xFFFFu
uint16_t bp_crc16_update(uint16_t crc, uint8_t byte);
uint16_t bp_crc16(const uint8_t *data, size_t len);

/* ---- COBS (PROTOCOL.md section 2) ---------------------------------------------------------- */

/* Worst-case encoded size of `len` raw bytes (without the delimiter). */
#define BP_COBS_MAX_ENCODED(len) ((len) + (len) / 254u + 1u)

/* Encode `len` bytes into `out` (no delimiter). Returns the encoded length, or 0 when `cap` is
 * too small (an encoding is never empty). A final run of exactly 254 non-zero bytes is not
 * followed by an empty 0x01 block. */
size_t bp_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap);

/* Decode one COBS block (delimiter removed). Returns BP_OK and the length in *out_len, BP_ERR_COBS
 * when malformed (a 0x00 inside, or a code running past the end), BP_ERR_BUFFER when `cap` is too
 * small. The output is never longer than len - 1. */
bp_result_t bp_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap, size_t *out_len);

/* ---- Packets <-> bytes ---------------------------------------------------------------------- */

/* Body size of a known type, 0 for an unknown type. */
size_t bp_body_size(uint8_t type);
/* Raw frame size (header + body + CRC) of a known type, 0 for an unknown type. */
size_t bp_raw_frame_size(uint8_t type);

/* Write the body only (field by field, little-endian). Returns its length, 0 on unknown type or
 * small buffer. */
size_t bp_encode_body(const bp_packet_t *packet, uint8_t *out, size_t cap);
/* Raw frame: version, type, body, CRC16 little-endian. Returns its length or 0. */
size_t bp_encode_raw(const bp_packet_t *packet, uint8_t *out, size_t cap);
/* What a sender writes: COBS(raw frame) followed by 0x00. Returns its length or 0. A buffer of
 * BP_MAX_WIRE_FRAME bytes is always enough. */
size_t bp_encode_wire(const bp_packet_t *packet, uint8_t *out, size_t cap);

/* Check and decode one raw (un-stuffed) frame. Order of checks as PROTOCOL.md section 2 and the
 * Python reference: length >= 4, CRC, version, known type, exact body length. */
bp_result_t bp_decode_raw(const uint8_t *raw, size_t len, bp_packet_t *out);
/* Decode one COBS block (the bytes between two delimiters). */
bp_result_t bp_decode_encoded(const uint8_t *encoded, size_t len, bp_packet_t *out);

/* ---- Streaming decoder ---------------------------------------------------------------------- */

/* Counters, with the same names and meaning as the Python Framer's FramerStats (per-sensor
 * sequence bookkeeping is left to the host). */
typedef struct {
    uint32_t bytes_in;
    uint32_t frames_ok;
    uint32_t crc_errors;
    uint32_t cobs_errors;
    uint32_t length_errors;
    uint32_t version_errors;
    uint32_t unknown_types;
    uint32_t oversize;        /* runs longer than BP_MAX_ENCODED_FRAME without a delimiter */
    uint32_t resyncs;         /* times bytes were thrown away to find a frame boundary */
    uint32_t bytes_discarded; /* garbage bytes dropped (delimiters of dropped pieces included) */
    uint32_t recovered;       /* frames saved from the tail of a rejected piece */
} bp_decoder_stats_t;

/* The whole state of one byte-stream reader; the caller owns it (one per stream). */
typedef struct {
    uint8_t buf[BP_MAX_ENCODED_FRAME]; /* bytes of the current piece */
    uint16_t len;                      /* bytes of the piece held in buf (its tail once overflowed) */
    uint8_t overflowed;                /* current piece grew past BP_MAX_ENCODED_FRAME */
    bp_decoder_stats_t stats;
} bp_decoder_t;

typedef void (*bp_packet_cb)(const bp_packet_t *packet, void *ctx);

void bp_decoder_init(bp_decoder_t *dec);
/* Take one byte of the stream. Returns 1 and fills *out when this byte completed a good frame
 * (only a delimiter can), else 0. */
int bp_decoder_push(bp_decoder_t *dec, uint8_t byte, bp_packet_t *out);
/* Take a chunk; call `cb` (may be NULL) for each frame it completes, in order. Returns the number
 * of frames. The result does not depend on how the stream is cut into chunks. */
size_t bp_decoder_feed(bp_decoder_t *dec, const uint8_t *data, size_t len, bp_packet_cb cb, void *ctx);
/* Bytes of an incomplete piece held until its delimiter arrives (at most BP_MAX_ENCODED_FRAME). */
size_t bp_decoder_pending(const bp_decoder_t *dec);
/* Sum of all rejection counters (frames_bad of the Python Framer). */
uint32_t bp_decoder_frames_bad(const bp_decoder_stats_t *stats);

/* ---- Fixed-point scaling (PROTOCOL.md section 6) ------------------------------------------ */
/*
 * +-32768 counts = +- the full scale announced in HELLO. "milli" helpers work in thousandths of
 * the full-scale unit: mg for an accelerometer range in g, mdps for a gyroscope range in deg/s,
 * nT (= milli-uT) for a magnetometer range in uT. Results are rounded half away from zero; the
 * *_to_counts helpers saturate at -32768 and 32767. A full scale of 0 gives 0.
 */
int32_t bp_counts_to_milli(int16_t counts, uint16_t full_scale);
int16_t bp_milli_to_counts(int32_t milli, uint16_t full_scale);

#define bp_acc_counts_to_mg(counts, range_g) bp_counts_to_milli((counts), (range_g))
#define bp_acc_mg_to_counts(mg, range_g) bp_milli_to_counts((mg), (range_g))
#define bp_gyr_counts_to_mdps(counts, range_dps) bp_counts_to_milli((counts), (range_dps))
#define bp_gyr_mdps_to_counts(mdps, range_dps) bp_milli_to_counts((mdps), (range_dps))
#define bp_mag_counts_to_nT(counts, range_uT) bp_counts_to_milli((counts), (range_uT))
#define bp_mag_nT_to_counts(nT, range_uT) bp_milli_to_counts((nT), (range_uT))

/* SI units: acceleration in mm/s^2 (standard gravity 9.80665 m/s^2), angular rate in mrad/s. */
int32_t bp_acc_counts_to_mm_s2(int16_t counts, uint16_t range_g);
int16_t bp_acc_mm_s2_to_counts(int32_t mm_s2, uint16_t range_g);
int32_t bp_gyr_counts_to_mrad_s(int16_t counts, uint16_t range_dps);
int16_t bp_gyr_mrad_s_to_counts(int32_t mrad_s, uint16_t range_dps);

#ifdef __cplusplus
}
#endif

#endif /* BODYPAD_PROTOCOL_H */
