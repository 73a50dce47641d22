/*
 * bodypad wire protocol v1, portable C99 core. Spec: firmware/PROTOCOL.md; Python reference:
 * src/bodypad/protocol/. Golden vectors: tests/vectors/ (checked by firmware/test/).
 *
 * Written for 8-bit MCUs too: `int` may be 16 bits, so every shift is done on a uint32_t and
 * every narrowing is explicit.
 */
#include "bodypad_protocol.h"

#include <string.h>

const uint8_t bp_known_encoded_sizes[BP_KNOWN_ENCODED_SIZES_COUNT] = {
    (uint8_t)(BP_HEADER_SIZE + BP_SAMPLE_MAG_BODY_SIZE + BP_CRC_SIZE + 1u), /* 30 */
    (uint8_t)(BP_HEADER_SIZE + BP_SAMPLE_BODY_SIZE + BP_CRC_SIZE + 1u),     /* 24 */
    (uint8_t)(BP_HEADER_SIZE + BP_HELLO_BODY_SIZE + BP_CRC_SIZE + 1u),      /* 22 */
    (uint8_t)(BP_HEADER_SIZE + BP_STATUS_BODY_SIZE + BP_CRC_SIZE + 1u),     /* 20 */
};

const char *bp_result_counter(bp_result_t result)
{
    switch (result) {
    case BP_OK:
        return "frames_ok";
    case BP_ERR_COBS:
        return "cobs_errors";
    case BP_ERR_LENGTH:
        return "length_errors";
    case BP_ERR_CRC:
        return "crc_errors";
    case BP_ERR_VERSION:
        return "version_errors";
    case BP_ERR_UNKNOWN_TYPE:
        return "unknown_types";
    case BP_ERR_BUFFER:
    default:
        return "buffer";
    }
}

/* ---- CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, no final XOR (section 1).
 * Bitwise, no table: 8 shifts per byte is cheap at a few hundred frames per second. */

uint16_t bp_crc16_update(uint16_t crc, uint8_t byte)
{
    uint8_t bit;
    crc = (uint16_t)(crc ^ (uint16_t)((uint32_t)byte << 8));
    for (bit = 0; bit < 8u; ++bit) {
        if (crc & 0x8000u) {
            crc = (uint16_t)(((uint32_t)crc << 1) ^ 0x1021u);
        } else {
            crc = (uint16_t)((uint32_t)crc << 1);
        }
    }
    return crc;
}

uint16_t bp_crc16(const uint8_t *data, size_t len)
{
    uint16_t crc = BP_CRC16_INIT;
    size_t i;
    for (i = 0; i < len; ++i) {
        crc = bp_crc16_update(crc, data[i]);
    }
    return crc;
}

/* ---- COBS (section 2; Cheshire & Baker 1999) ------------------------------------------------ */

size_t bp_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t read = 0;
    size_t write = 1;    /* out[0] is reserved for the first code byte */
    size_t code_at = 0;  /* where the current block's code byte goes */
    uint8_t code = 1;    /* block length + 1 so far */

    if (cap < 1u) {
        return 0;
    }
    while (read < len) {
        if (in[read] == 0u) {
            out[code_at] = code;
            code_at = write;
            if (write >= cap) {
                return 0;
            }
            ++write;
            code = 1;
        } else {
            if (write >= cap) {
                return 0;
            }
            out[write++] = in[read];
            ++code;
            if (code == 0xFFu) {
                /* 254 data bytes: close the block without an implied zero. At the very end of
                 * the input no empty block follows (section 2). */
                out[code_at] = code;
                if (read + 1u == len) {
                    return write;
                }
                code_at = write;
                if (write >= cap) {
                    return 0;
                }
                ++write;
                code = 1;
            }
        }
        ++read;
    }
    out[code_at] = code;
    return write;
}

bp_result_t bp_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap, size_t *out_len)
{
    size_t i = 0;
    size_t n = 0;
    while (i < len) {
        uint8_t code = in[i];
        size_t end;
        size_t j;
        if (code == 0u) {
            return BP_ERR_COBS; /* 0x00 inside a block */
        }
        end = i + code;
        if (end > len) {
            return BP_ERR_COBS; /* code runs past the end of the block */
        }
        for (j = i + 1u; j < end; ++j) {
            if (in[j] == 0u) {
                return BP_ERR_COBS;
            }
            if (n >= cap) {
                return BP_ERR_BUFFER;
            }
            out[n++] = in[j];
        }
        i = end;
        if (code != 0xFFu && i < len) {
            if (n >= cap) {
                return BP_ERR_BUFFER;
            }
            out[n++] = 0u;
        }
    }
    *out_len = n;
    return BP_OK;
}

/* ---- Little-endian field access (section 1: no padding, offsets exact) ------------------- */

static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)((v >> 24) & 0xFFu);
}

/* Two's complement by value, not by reinterpreting memory. */
static void put_i16(uint8_t *p, int16_t v)
{
    int32_t wide = v;
    put_u16(p, (uint16_t)(wide < 0 ? wide + 65536L : wide));
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)((uint32_t)p[0] | ((uint32_t)p[1] << 8));
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static int16_t get_i16(const uint8_t *p)
{
    int32_t v = (int32_t)get_u16(p);
    return (int16_t)(v >= 32768L ? v - 65536L : v);
}

static int8_t get_i8(uint8_t b)
{
    int16_t v = b;
    return (int8_t)(v >= 128 ? v - 256 : v);
}

static uint8_t i8_byte(int8_t v)
{
    int16_t wide = v;
    return (uint8_t)(wide < 0 ? wide + 256 : wide);
}

/* ---- Bodies (section 4) -------------------------------------------------------------------- */

size_t bp_body_size(uint8_t type)
{
    switch (type) {
    case BP_TYPE_HELLO:
        return BP_HELLO_BODY_SIZE;
    case BP_TYPE_SAMPLE:
        return BP_SAMPLE_BODY_SIZE;
    case BP_TYPE_SAMPLE_MAG:
        return BP_SAMPLE_MAG_BODY_SIZE;
    case BP_TYPE_STATUS:
        return BP_STATUS_BODY_SIZE;
    default:
        return 0;
    }
}

size_t bp_raw_frame_size(uint8_t type)
{
    size_t body = bp_body_size(type);
    return body ? BP_HEADER_SIZE + body + BP_CRC_SIZE : 0u;
}

size_t bp_encode_body(const bp_packet_t *packet, uint8_t *out, size_t cap)
{
    size_t size = bp_body_size(packet->type);
    if (size == 0u || cap < size) {
        return 0;
    }
    switch (packet->type) {
    case BP_TYPE_HELLO: {
        const bp_hello_t *h = &packet->body.hello;
        out[0] = h->sensor_id;
        out[1] = h->imu_model;
        out[2] = h->acc_range_g;
        out[3] = h->flags;
        put_u16(out + 4, h->gyr_range_dps);
        put_u16(out + 6, h->mag_range_uT);
        put_u16(out + 8, h->odr_hz);
        out[10] = h->fw_major;
        out[11] = h->fw_minor;
        out[12] = h->fw_patch;
        put_u32(out + 13, h->uid);
        break;
    }
    case BP_TYPE_SAMPLE:
    case BP_TYPE_SAMPLE_MAG: {
        const bp_sample_t *s = &packet->body.sample;
        unsigned axis;
        out[0] = s->sensor_id;
        put_u16(out + 1, s->seq);
        put_u32(out + 3, s->t_device_us);
        for (axis = 0; axis < 3u; ++axis) {
            put_i16(out + 7 + 2u * axis, s->acc[axis]);
            put_i16(out + 13 + 2u * axis, s->gyr[axis]);
            if (packet->type == BP_TYPE_SAMPLE_MAG) {
                put_i16(out + 19 + 2u * axis, s->mag[axis]);
            }
        }
        break;
    }
    case BP_TYPE_STATUS: {
        const bp_status_t *st = &packet->body.status;
        out[0] = st->sensor_id;
        put_u16(out + 1, st->battery_mv);
        out[3] = st->battery_pct;
        out[4] = i8_byte(st->rssi_dbm);
        put_u32(out + 5, st->dropped_samples);
        put_u32(out + 9, st->uptime_ms);
        put_i16(out + 13, st->temperature_cdeg);
        break;
    }
    default:
        return 0;
    }
    return size;
}

static void decode_body(uint8_t type, const uint8_t *in, bp_packet_t *out)
{
    memset(out, 0, sizeof *out);
    out->type = type;
    switch (type) {
    case BP_TYPE_HELLO: {
        bp_hello_t *h = &out->body.hello;
        h->sensor_id = in[0];
        h->imu_model = in[1];
        h->acc_range_g = in[2];
        h->flags = in[3];
        h->gyr_range_dps = get_u16(in + 4);
        h->mag_range_uT = get_u16(in + 6);
        h->odr_hz = get_u16(in + 8);
        h->fw_major = in[10];
        h->fw_minor = in[11];
        h->fw_patch = in[12];
        h->uid = get_u32(in + 13);
        break;
    }
    case BP_TYPE_SAMPLE:
    case BP_TYPE_SAMPLE_MAG: {
        bp_sample_t *s = &out->body.sample;
        unsigned axis;
        s->sensor_id = in[0];
        s->seq = get_u16(in + 1);
        s->t_device_us = get_u32(in + 3);
        for (axis = 0; axis < 3u; ++axis) {
            s->acc[axis] = get_i16(in + 7 + 2u * axis);
            s->gyr[axis] = get_i16(in + 13 + 2u * axis);
            if (type == BP_TYPE_SAMPLE_MAG) {
                s->mag[axis] = get_i16(in + 19 + 2u * axis);
            }
        }
        break;
    }
    case BP_TYPE_STATUS: {
        bp_status_t *st = &out->body.status;
        st->sensor_id = in[0];
        st->battery_mv = get_u16(in + 1);
        st->battery_pct = in[3];
        st->rssi_dbm = get_i8(in[4]);
        st->dropped_samples = get_u32(in + 5);
        st->uptime_ms = get_u32(in + 9);
        st->temperature_cdeg = get_i16(in + 13);
        break;
    }
    default:
        break;
    }
}

/* ---- Frames (sections 1 and 2) --------------------------------------------------------------- */

size_t bp_encode_raw(const bp_packet_t *packet, uint8_t *out, size_t cap)
{
    size_t body;
    uint16_t crc;
    if (cap < BP_HEADER_SIZE + BP_CRC_SIZE) {
        return 0;
    }
    out[0] = (uint8_t)BP_PROTOCOL_VERSION;
    out[1] = packet->type;
    body = bp_encode_body(packet, out + BP_HEADER_SIZE, cap - BP_HEADER_SIZE - BP_CRC_SIZE);
    if (body == 0u) {
        return 0;
    }
    crc = bp_crc16(out, BP_HEADER_SIZE + body);
    put_u16(out + BP_HEADER_SIZE + body, crc);
    return BP_HEADER_SIZE + body + BP_CRC_SIZE;
}

size_t bp_encode_wire(const bp_packet_t *packet, uint8_t *out, size_t cap)
{
    uint8_t raw[BP_MAX_RAW_FRAME];
    size_t raw_len = bp_encode_raw(packet, raw, sizeof raw);
    size_t enc_len;
    if (raw_len == 0u || cap < 2u) {
        return 0;
    }
    enc_len = bp_cobs_encode(raw, raw_len, out, cap - 1u);
    if (enc_len == 0u) {
        return 0;
    }
    out[enc_len] = 0u; /* delimiter */
    return enc_len + 1u;
}

bp_result_t bp_decode_raw(const uint8_t *raw, size_t len, bp_packet_t *out)
{
    size_t body;
    if (len < BP_HEADER_SIZE + BP_CRC_SIZE) {
        return BP_ERR_LENGTH;
    }
    if (bp_crc16(raw, len - BP_CRC_SIZE) != get_u16(raw + len - BP_CRC_SIZE)) {
        return BP_ERR_CRC;
    }
    if (raw[0] != BP_PROTOCOL_VERSION) {
        return BP_ERR_VERSION;
    }
    body = bp_body_size(raw[1]);
    if (body == 0u) {
        return BP_ERR_UNKNOWN_TYPE;
    }
    if (len - BP_HEADER_SIZE - BP_CRC_SIZE != body) {
        return BP_ERR_LENGTH;
    }
    decode_body(raw[1], raw + BP_HEADER_SIZE, out);
    return BP_OK;
}

bp_result_t bp_decode_encoded(const uint8_t *encoded, size_t len, bp_packet_t *out)
{
    /* Decoded output is at most len - 1 bytes; anything longer than a known frame is a length
     * error, so a small buffer plus a length check is enough. */
    uint8_t raw[BP_MAX_ENCODED_FRAME];
    size_t raw_len = 0;
    bp_result_t r;
    if (len > sizeof raw) {
        /* Longer than any piece a reader accepts: still classify it (COBS, then length). */
        size_t i = 0;
        while (i < len) {
            uint8_t code = encoded[i];
            size_t j;
            if (code == 0u || i + code > len) {
                return BP_ERR_COBS;
            }
            for (j = i + 1u; j < i + code; ++j) {
                if (encoded[j] == 0u) {
                    return BP_ERR_COBS;
                }
            }
            i += code;
        }
        return BP_ERR_LENGTH;
    }
    r = bp_cobs_decode(encoded, len, raw, sizeof raw, &raw_len);
    if (r != BP_OK) {
        return r;
    }
    return bp_decode_raw(raw, raw_len, out);
}

/* ---- Streaming decoder (section 2, "Rules for readers") ------------------------------------
 *
 * Mirrors src/bodypad/protocol/framer.py. The stream is split at 0x00; empty pieces are idle
 * fill. A rejected piece is counted once (resyncs + its counter) unless a known-length tail of it
 * decodes, in which case only the garbage before that tail is discarded. A run longer than
 * BP_MAX_ENCODED_FRAME counts as one oversize error and one resync when it grows past the limit;
 * its bytes are discarded as they arrive, and when its delimiter comes only a frame glued to its
 * end can still be saved. A run that long can never decode as a whole (every known frame is
 * shorter than 32 bytes), so once overflowed only the last bytes are kept.
 */

#define BP_TAIL_KEEP 30u /* longest known encoded size: all that recovery ever looks at */

void bp_decoder_init(bp_decoder_t *dec)
{
    memset(dec, 0, sizeof *dec);
}

size_t bp_decoder_pending(const bp_decoder_t *dec)
{
    return dec->overflowed ? BP_MAX_ENCODED_FRAME : dec->len;
}

uint32_t bp_decoder_frames_bad(const bp_decoder_stats_t *s)
{
    return s->crc_errors + s->cobs_errors + s->length_errors + s->version_errors + s->unknown_types +
           s->oversize;
}

static void count_rejection(bp_decoder_stats_t *s, bp_result_t r)
{
    switch (r) {
    case BP_ERR_COBS:
        ++s->cobs_errors;
        break;
    case BP_ERR_CRC:
        ++s->crc_errors;
        break;
    case BP_ERR_VERSION:
        ++s->version_errors;
        break;
    case BP_ERR_UNKNOWN_TYPE:
        ++s->unknown_types;
        break;
    case BP_ERR_LENGTH:
    case BP_ERR_BUFFER:
    default:
        ++s->length_errors;
        break;
    }
}

/* Try the last L bytes of the held piece for each known encoded length L shorter than the piece
 * (`piece_len` is the piece's logical length, which may exceed what is held). */
static uint8_t recover_tail(const bp_decoder_t *dec, size_t piece_len, bp_packet_t *out)
{
    unsigned k;
    for (k = 0; k < BP_KNOWN_ENCODED_SIZES_COUNT; ++k) {
        size_t size = bp_known_encoded_sizes[k];
        if (piece_len > size && dec->len >= size) {
            if (bp_decode_encoded(dec->buf + dec->len - size, size, out) == BP_OK) {
                return (uint8_t)size;
            }
        }
    }
    return 0;
}

/* A delimiter ended a non-empty piece. */
static int end_piece(bp_decoder_t *dec, bp_packet_t *out)
{
    bp_decoder_stats_t *s = &dec->stats;
    size_t piece_len = dec->overflowed ? BP_MAX_ENCODED_FRAME : dec->len;
    uint8_t counted = dec->overflowed; /* an overflowed run was counted when it overflowed */
    bp_result_t r = BP_ERR_LENGTH;     /* an overflowed run cannot decode as a whole */
    uint8_t size;
    int got = 0;

    if (!counted) {
        r = bp_decode_encoded(dec->buf, dec->len, out);
    }
    if (r == BP_OK) {
        got = 1;
    } else {
        if (!counted) {
            ++s->resyncs;
        }
        size = recover_tail(dec, piece_len, out);
        if (size == 0u) {
            if (!counted) {
                count_rejection(s, r);
            }
            s->bytes_discarded += (uint32_t)piece_len + 1u;
        } else {
            s->bytes_discarded += (uint32_t)(piece_len - size);
            ++s->recovered;
            got = 1;
        }
    }
    if (got) {
        ++s->frames_ok;
    }
    dec->len = 0;
    dec->overflowed = 0;
    return got;
}

int bp_decoder_push(bp_decoder_t *dec, uint8_t byte, bp_packet_t *out)
{
    bp_decoder_stats_t *s = &dec->stats;
    ++s->bytes_in;
    if (byte == 0u) {
        if (dec->len == 0u && !dec->overflowed) {
            return 0; /* idle fill */
        }
        return end_piece(dec, out);
    }
    if (dec->overflowed) {
        /* Inside an over-long run: each new byte pushes the oldest one out of the
         * BP_MAX_ENCODED_FRAME window; only the last BP_TAIL_KEEP bytes are actually held. */
        ++s->bytes_discarded;
        if (dec->len == BP_MAX_ENCODED_FRAME) {
            memmove(dec->buf, dec->buf + dec->len - (BP_TAIL_KEEP - 1u), BP_TAIL_KEEP - 1u);
            dec->len = (uint16_t)(BP_TAIL_KEEP - 1u);
        }
        dec->buf[dec->len++] = byte;
        return 0;
    }
    if (dec->len < BP_MAX_ENCODED_FRAME) {
        dec->buf[dec->len++] = byte;
        return 0;
    }
    /* One byte past the longest acceptable piece: garbage, counted once per run. */
    dec->overflowed = 1;
    ++s->oversize;
    ++s->resyncs;
    ++s->bytes_discarded;
    memmove(dec->buf, dec->buf + dec->len - (BP_TAIL_KEEP - 1u), BP_TAIL_KEEP - 1u);
    dec->len = (uint16_t)(BP_TAIL_KEEP - 1u);
    dec->buf[dec->len++] = byte;
    return 0;
}

size_t bp_decoder_feed(bp_decoder_t *dec, const uint8_t *data, size_t len, bp_packet_cb cb, void *ctx)
{
    size_t i;
    size_t frames = 0;
    bp_packet_t packet;
    for (i = 0; i < len; ++i) {
        if (bp_decoder_push(dec, data[i], &packet)) {
            ++frames;
            if (cb != NULL) {
                cb(&packet, ctx);
            }
        }
    }
    return frames;
}

/* ---- Fixed-point scaling (section 6) ------------------------------------------------------- */

/* num / den rounded half away from zero; den > 0; |num| < 2^62. */
static int64_t div_round(int64_t num, int64_t den)
{
    if (num >= 0) {
        return (2 * num + den) / (2 * den);
    }
    return -((2 * -num + den) / (2 * den));
}

static int16_t saturate_i16(int64_t v)
{
    if (v > 32767) {
        return 32767;
    }
    if (v < -32768) {
        return -32768;
    }
    return (int16_t)v;
}

/* value = counts * full_scale * 1000 / 32768 = counts * full_scale * 125 / 4096 */
int32_t bp_counts_to_milli(int16_t counts, uint16_t full_scale)
{
    return (int32_t)div_round((int64_t)counts * full_scale * 125, 4096);
}

/* counts = milli * 4096 / (full_scale * 125); inputs beyond twice the full scale saturate
 * before multiplying, so nothing overflows. */
int16_t bp_milli_to_counts(int32_t milli, uint16_t full_scale)
{
    int64_t limit = 2000 * (int64_t)full_scale + 2;
    if (full_scale == 0u) {
        return 0;
    }
    if (milli > limit) {
        return 32767;
    }
    if (milli < -limit) {
        return -32768;
    }
    return saturate_i16(div_round((int64_t)milli * 4096, (int64_t)full_scale * 125));
}

/* Standard gravity 9.80665 m/s^2 = 980665 / 100000 (CGPM 1901):
 * mm/s^2 = counts * g * 9806.65 / 32768 = counts * g * 980665 / 3276800. */
#define BP_G0_NUM 980665
#define BP_G0_DEN 3276800

int32_t bp_acc_counts_to_mm_s2(int16_t counts, uint16_t range_g)
{
    return (int32_t)div_round((int64_t)counts * range_g * BP_G0_NUM, BP_G0_DEN);
}

int16_t bp_acc_mm_s2_to_counts(int32_t mm_s2, uint16_t range_g)
{
    int64_t limit = 2 * 9807 * (int64_t)range_g + 2;
    if (range_g == 0u) {
        return 0;
    }
    if (mm_s2 > limit) {
        return 32767;
    }
    if (mm_s2 < -limit) {
        return -32768;
    }
    return saturate_i16(div_round((int64_t)mm_s2 * BP_G0_DEN, (int64_t)range_g * BP_G0_NUM));
}

/* pi ~ 314159265 / 10^8 (error 3.6e-9):
 * mrad/s = counts * dps * pi/180 * 1000 / 32768 = counts * dps * 314159265 / (180 * 32768 * 10^5) */
#define BP_PI_NUM 314159265LL
#define BP_RAD_DEN (180LL * 32768LL * 100000LL)

int32_t bp_gyr_counts_to_mrad_s(int16_t counts, uint16_t range_dps)
{
    return (int32_t)div_round((int64_t)counts * range_dps * BP_PI_NUM, BP_RAD_DEN);
}

int16_t bp_gyr_mrad_s_to_counts(int32_t mrad_s, uint16_t range_dps)
{
    int64_t limit = 2 * 18 * (int64_t)range_dps + 2; /* 2 x full scale in mrad/s, rounded up */
    if (range_dps == 0u) {
        return 0;
    }
    if (mrad_s > limit) {
        return 32767;
    }
    if (mrad_s < -limit) {
        return -32768;
    }
    return saturate_i16(div_round((int64_t)mrad_s * BP_RAD_DEN, (int64_t)range_dps * BP_PI_NUM));
}
