/*
 * Host tests of the C protocol core (firmware/common/) against the golden vectors in
 * tests/vectors/ (PROTOCOL.md section 9) and against the rules of PROTOCOL.md.
 *
 *   test_protocol VECTORS_DIR
 *
 * Prints one line per failed check and a summary; exits 0 only when every check passed.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bodypad_node.h"
#include "bodypad_protocol.h"
#include "packet_text.h"

static int checks;
static int failures;

#include "check.h"

/* ---- deterministic PRNG (xorshift64*) -------------------------------------------------------- */

static unsigned long long rng_state = 0x9E3779B97F4A7C15ULL;

static unsigned long long rng_next(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}

/* Uniform in [lo, hi]. */
static long long rng_range(long long lo, long long hi)
{
    return lo + (long long)(rng_next() % (unsigned long long)(hi - lo + 1));
}

static unsigned char rng_nonzero_byte(void)
{
    return (unsigned char)rng_range(1, 255);
}

/* ---- vector files ---------------------------------------------------------------------------- */

#define MAX_VECTORS 256

typedef struct {
    char name[64];
    char fields[512]; /* "TYPE key=value ..." */
    unsigned char raw[64];
    size_t raw_len;
    unsigned char wire[64];
    size_t wire_len;
} golden_t;

typedef struct {
    char name[64];
    char counter[32];
    unsigned char wire[300];
    size_t wire_len;
} bad_t;

static golden_t golden[MAX_VECTORS];
static size_t n_golden;
static bad_t bad[MAX_VECTORS];
static size_t n_bad;

static char *trim(char *s)
{
    char *end;
    while (*s == ' ' || *s == '\t') {
        ++s;
    }
    end = s + strlen(s);
    while (end > s && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\n' || end[-1] == '\r')) {
        *--end = '\0';
    }
    return s;
}

/* Split "a : b : c" at " : "; returns the number of parts. */
static int split_parts(char *line, char **parts, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        char *sep = strstr(p, " : ");
        parts[n++] = p;
        if (sep == NULL) {
            break;
        }
        *sep = '\0';
        p = sep + 3;
    }
    return n;
}

static int load_vectors(const char *dir)
{
    char path[1024];
    char line[2048];
    FILE *f;

    snprintf(path, sizeof path, "%s/frames.txt", dir);
    f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "cannot open %s\n", path);
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        char *parts[4];
        char *head;
        char *space;
        golden_t *g;
        long n;
        if (line[0] == '#' || trim(line)[0] == '\0') {
            continue;
        }
        if (split_parts(trim(line), parts, 4) != 3 || n_golden == MAX_VECTORS) {
            fprintf(stderr, "bad line in frames.txt: %s\n", line);
            fclose(f);
            return -1;
        }
        g = &golden[n_golden++];
        head = trim(parts[0]);
        space = strchr(head, ' ');
        if (space == NULL) {
            fclose(f);
            return -1;
        }
        *space = '\0';
        snprintf(g->name, sizeof g->name, "%s", head);
        snprintf(g->fields, sizeof g->fields, "%s", trim(space + 1));
        n = bp_hex_decode(trim(parts[1]), g->raw, sizeof g->raw);
        g->raw_len = n < 0 ? 0 : (size_t)n;
        n = bp_hex_decode(trim(parts[2]), g->wire, sizeof g->wire);
        g->wire_len = n < 0 ? 0 : (size_t)n;
        if (g->raw_len == 0 || g->wire_len == 0) {
            fprintf(stderr, "bad hex in frames.txt vector %s\n", g->name);
            fclose(f);
            return -1;
        }
    }
    fclose(f);

    snprintf(path, sizeof path, "%s/bad_frames.txt", dir);
    f = fopen(path, "r");
    if (f == NULL) {
        fprintf(stderr, "cannot open %s\n", path);
        return -1;
    }
    while (fgets(line, sizeof line, f)) {
        char *parts[3];
        bad_t *b;
        long n;
        if (line[0] == '#' || trim(line)[0] == '\0') {
            continue;
        }
        if (split_parts(trim(line), parts, 3) != 2 || n_bad == MAX_VECTORS) {
            fprintf(stderr, "bad line in bad_frames.txt: %s\n", line);
            fclose(f);
            return -1;
        }
        b = &bad[n_bad++];
        if (sscanf(parts[0], "%63s %31s", b->name, b->counter) != 2) {
            fclose(f);
            return -1;
        }
        n = bp_hex_decode(trim(parts[1]), b->wire, sizeof b->wire);
        if (n <= 0) {
            fclose(f);
            return -1;
        }
        b->wire_len = (size_t)n;
    }
    fclose(f);
    return 0;
}

static const char *hex(const unsigned char *p, size_t n)
{
    static char buf[2 * 300 + 1];
    size_t i;
    for (i = 0; i < n && i < 300; ++i) {
        sprintf(buf + 2 * i, "%02x", p[i]);
    }
    buf[2 * (i < 300 ? i : 300)] = '\0';
    return buf;
}

static uint32_t counter_value(const bp_decoder_stats_t *s, const char *name)
{
    if (strcmp(name, "crc_errors") == 0) return s->crc_errors;
    if (strcmp(name, "cobs_errors") == 0) return s->cobs_errors;
    if (strcmp(name, "length_errors") == 0) return s->length_errors;
    if (strcmp(name, "version_errors") == 0) return s->version_errors;
    if (strcmp(name, "unknown_types") == 0) return s->unknown_types;
    if (strcmp(name, "oversize") == 0) return s->oversize;
    if (strcmp(name, "frames_ok") == 0) return s->frames_ok;
    return 0xFFFFFFFFu;
}

/* ---- CRC and COBS ---------------------------------------------------------------------------- */

static void test_crc(void)
{
    const uint8_t check[] = "123456789";
    uint16_t crc = BP_CRC16_INIT;
    size_t i;
    CHECK(bp_crc16(check, 9) == 0x29B1u, "check value 0x%04x", bp_crc16(check, 9));
    for (i = 0; i < 9; ++i) {
        crc = bp_crc16_update(crc, check[i]);
    }
    CHECK(crc == 0x29B1u, "incremental 0x%04x", crc);
    CHECK(bp_crc16(check, 0) == 0xFFFFu, "empty");
}

/* Byte-at-a-time encoder after Cheshire & Baker (1999), valid for inputs shorter than 254 bytes. */
static size_t reference_cobs(const uint8_t *in, size_t len, uint8_t *out)
{
    size_t code_at = 0, w = 1, i;
    uint8_t code = 1;
    for (i = 0; i < len; ++i) {
        if (in[i] == 0) {
            out[code_at] = code;
            code_at = w++;
            code = 1;
        } else {
            out[w++] = in[i];
            ++code;
        }
    }
    out[code_at] = code;
    return w;
}

static void test_cobs(void)
{
    uint8_t in[800], enc[820], dec[800], ref[820];
    size_t n, m, i, len;
    struct {
        const char *raw;
        size_t raw_len;
        const char *enc;
        size_t enc_len;
    } known[] = {
        {"", 0, "\x01", 1},
        {"\x00", 1, "\x01\x01", 2},
        {"\x00\x00", 2, "\x01\x01\x01", 3},
        {"\x11\x22\x00\x33", 4, "\x03\x11\x22\x02\x33", 5},
        {"\x11\x00\x00\x00", 4, "\x02\x11\x01\x01\x01", 5},
    };
    for (i = 0; i < sizeof known / sizeof known[0]; ++i) {
        n = bp_cobs_encode((const uint8_t *)known[i].raw, known[i].raw_len, enc, sizeof enc);
        CHECK(n == known[i].enc_len && memcmp(enc, known[i].enc, n) == 0, "known %u: %s", (unsigned)i,
              hex(enc, n));
        CHECK(bp_cobs_decode(enc, n, dec, sizeof dec, &m) == BP_OK && m == known[i].raw_len &&
                  memcmp(dec, known[i].raw, m) == 0,
              "known decode %u", (unsigned)i);
    }
    /* 254 non-zero bytes: one 0xFF block, no empty 0x01 block after it (section 2). */
    for (i = 0; i < 254; ++i) {
        in[i] = (uint8_t)(i + 1);
    }
    n = bp_cobs_encode(in, 254, enc, sizeof enc);
    CHECK(n == 255 && enc[0] == 0xFF && memcmp(enc + 1, in, 254) == 0, "254 run: %u bytes", (unsigned)n);
    in[0] = 0;
    for (i = 0; i < 254; ++i) {
        in[i + 1] = (uint8_t)(i + 1);
    }
    n = bp_cobs_encode(in, 255, enc, sizeof enc);
    CHECK(n == 256 && enc[0] == 0x01 && enc[1] == 0xFF && memcmp(enc + 2, in + 1, 254) == 0, "0 + 254 run");
    /* Too small a buffer is refused, never overrun. */
    CHECK(bp_cobs_encode(in, 10, enc, 10) == 0, "cap");
    CHECK(bp_cobs_decode((const uint8_t *)"\x05\x01\x02", 3, dec, sizeof dec, &m) == BP_ERR_COBS, "overrun");
    CHECK(bp_cobs_decode((const uint8_t *)"\x02\x01\x00", 3, dec, sizeof dec, &m) == BP_ERR_COBS, "zero");
    CHECK(bp_cobs_decode((const uint8_t *)"\x03\x01\x02", 3, dec, 1, &m) == BP_ERR_BUFFER, "dec cap");

    /* Random round trips, many lengths; short ones against the reference encoder. */
    for (i = 0; i < 3000; ++i) {
        size_t k;
        int zero_rate = (int)rng_range(0, 4); /* 0: no zeros ... 4: mostly zeros */
        len = (size_t)rng_range(0, 700);
        for (k = 0; k < len; ++k) {
            in[k] = rng_range(0, 3) < zero_rate ? 0 : (uint8_t)rng_range(1, 255);
        }
        n = bp_cobs_encode(in, len, enc, sizeof enc);
        CHECK(n > 0 && n <= BP_COBS_MAX_ENCODED(len), "len %u -> %u", (unsigned)len, (unsigned)n);
        CHECK(memchr(enc, 0, n) == NULL, "zero in encoding, len %u", (unsigned)len);
        CHECK(bp_cobs_decode(enc, n, dec, sizeof dec, &m) == BP_OK && m == len && memcmp(dec, in, len) == 0,
              "round trip len %u", (unsigned)len);
        if (len < 254) {
            size_t r = reference_cobs(in, len, ref);
            CHECK(n == len + 1 && r == n && memcmp(ref, enc, n) == 0, "reference len %u", (unsigned)len);
        }
    }
}

/* ---- (a) golden vectors ------------------------------------------------------------------------ */

static void test_golden(void)
{
    size_t i;
    unsigned types_seen = 0;
    CHECK(n_golden >= 4, "only %u vectors", (unsigned)n_golden);
    for (i = 0; i < n_golden; ++i) {
        const golden_t *g = &golden[i];
        bp_packet_t from_fields, decoded;
        uint8_t raw[64], wire[64];
        size_t raw_len, wire_len;
        char err[200];
        char text[512];
        if (bp_text_parse(g->fields, &from_fields, err, sizeof err) != 0) {
            CHECK(0, "%s: %s", g->name, err);
            continue;
        }
        types_seen |= from_fields.type == BP_TYPE_HELLO ? 1u
                      : from_fields.type == BP_TYPE_SAMPLE ? 2u
                      : from_fields.type == BP_TYPE_SAMPLE_MAG ? 4u
                                                               : 8u;
        /* Encode from the documented field values; compare byte for byte. */
        raw_len = bp_encode_raw(&from_fields, raw, sizeof raw);
        CHECK(raw_len == g->raw_len && memcmp(raw, g->raw, raw_len) == 0, "%s raw: got %s", g->name,
              hex(raw, raw_len));
        CHECK(raw_len == bp_raw_frame_size(from_fields.type), "%s raw size", g->name);
        wire_len = bp_encode_wire(&from_fields, wire, sizeof wire);
        CHECK(wire_len == g->wire_len && memcmp(wire, g->wire, wire_len) == 0, "%s wire: got %s", g->name,
              hex(wire, wire_len));
        CHECK(wire_len == raw_len + 2 && wire_len <= BP_RADIO_PAYLOAD_MAX && wire[wire_len - 1] == 0,
              "%s wire size %u", g->name, (unsigned)wire_len);
        /* An exactly sized buffer works, one byte less is refused. */
        CHECK(bp_encode_wire(&from_fields, wire, g->wire_len) == g->wire_len, "%s exact cap", g->name);
        CHECK(bp_encode_wire(&from_fields, wire, g->wire_len - 1) == 0, "%s short cap", g->name);

        /* Decode the golden wire bytes; compare field by field. */
        memset(&decoded, 0xA5, sizeof decoded);
        CHECK(bp_decode_encoded(g->wire, g->wire_len - 1, &decoded) == BP_OK, "%s decode", g->name);
        CHECK(bp_packet_equal(&decoded, &from_fields), "%s decoded fields differ", g->name);
        CHECK(bp_text_format(&decoded, text, sizeof text) > 0 && strcmp(text, g->fields) == 0,
              "%s text: %s", g->name, text);
        memset(&decoded, 0x5A, sizeof decoded);
        CHECK(bp_decode_raw(g->raw, g->raw_len, &decoded) == BP_OK && bp_packet_equal(&decoded, &from_fields),
              "%s raw decode", g->name);
        /* Through the streaming decoder too. */
        {
            bp_decoder_t dec;
            bp_packet_t out;
            size_t k;
            int got = 0;
            bp_decoder_init(&dec);
            for (k = 0; k < g->wire_len; ++k) {
                got += bp_decoder_push(&dec, g->wire[k], &out);
            }
            CHECK(got == 1 && bp_packet_equal(&out, &from_fields) && dec.stats.frames_ok == 1 &&
                      bp_decoder_frames_bad(&dec.stats) == 0 && dec.stats.resyncs == 0,
                  "%s stream", g->name);
        }
    }
    CHECK(types_seen == 15u, "vector types seen: %x", types_seen);
}

/* ---- (b) bad frames ---------------------------------------------------------------------------- */

static void test_bad_frames(void)
{
    size_t i;
    CHECK(n_bad >= 6, "only %u bad frames", (unsigned)n_bad);
    for (i = 0; i < n_bad; ++i) {
        const bad_t *b = &bad[i];
        bp_packet_t out;
        bp_decoder_t dec;
        bp_result_t r = bp_decode_encoded(b->wire, b->wire_len - 1, &out);
        CHECK(r != BP_OK && strcmp(bp_result_counter(r), b->counter) == 0, "%s: %s, want %s", b->name,
              bp_result_counter(r), b->counter);
        bp_decoder_init(&dec);
        CHECK(bp_decoder_feed(&dec, b->wire, b->wire_len, NULL, NULL) == 0, "%s delivered", b->name);
        CHECK(counter_value(&dec.stats, b->counter) == 1 && dec.stats.frames_ok == 0 &&
                  bp_decoder_frames_bad(&dec.stats) == 1 && dec.stats.resyncs == 1 &&
                  dec.stats.bytes_discarded == b->wire_len && dec.stats.bytes_in == b->wire_len,
              "%s: counter %s = %lu", b->name, b->counter, (unsigned long)counter_value(&dec.stats, b->counter));
    }
}

/* ---- (c) streams with garbage, fed in random chunkings ---------------------------------------- */

#define STREAM_CAP 1000000
#define MAX_EXPECTED 8000

static unsigned char stream[STREAM_CAP];
static size_t stream_len;
static bp_packet_t expected[MAX_EXPECTED];
static size_t n_expected;
static bp_packet_t got[MAX_EXPECTED];
static size_t n_got;

static void append(const unsigned char *p, size_t n)
{
    if (stream_len + n <= STREAM_CAP) {
        memcpy(stream + stream_len, p, n);
    }
    stream_len += n;
}

static void append_garbage(size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        unsigned char b = rng_nonzero_byte();
        append(&b, 1);
    }
}

static void random_packet(bp_packet_t *p)
{
    int axis;
    memset(p, 0, sizeof *p);
    switch (rng_range(0, 3)) {
    case 0:
        p->type = BP_TYPE_HELLO;
        p->body.hello.sensor_id = (uint8_t)rng_range(0, 254);
        p->body.hello.imu_model = (uint8_t)rng_range(0, 255);
        p->body.hello.acc_range_g = (uint8_t)rng_range(0, 255);
        p->body.hello.flags = (uint8_t)rng_range(0, 1);
        p->body.hello.gyr_range_dps = (uint16_t)rng_range(0, 65535);
        p->body.hello.mag_range_uT = (uint16_t)rng_range(0, 65535);
        p->body.hello.odr_hz = (uint16_t)rng_range(0, 65535);
        p->body.hello.fw_major = (uint8_t)rng_range(0, 255);
        p->body.hello.fw_minor = (uint8_t)rng_range(0, 255);
        p->body.hello.fw_patch = (uint8_t)rng_range(0, 255);
        p->body.hello.uid = (uint32_t)rng_range(0, 4294967295LL);
        break;
    case 1:
    case 2:
        p->type = rng_range(0, 1) ? BP_TYPE_SAMPLE : BP_TYPE_SAMPLE_MAG;
        p->body.sample.sensor_id = (uint8_t)rng_range(0, 254);
        p->body.sample.seq = (uint16_t)rng_range(0, 65535);
        p->body.sample.t_device_us = (uint32_t)rng_range(0, 4294967295LL);
        for (axis = 0; axis < 3; ++axis) {
            p->body.sample.acc[axis] = (int16_t)rng_range(-32768, 32767);
            p->body.sample.gyr[axis] = (int16_t)rng_range(-32768, 32767);
            if (p->type == BP_TYPE_SAMPLE_MAG) {
                p->body.sample.mag[axis] = (int16_t)rng_range(-32768, 32767);
            }
        }
        break;
    default:
        p->type = BP_TYPE_STATUS;
        p->body.status.sensor_id = (uint8_t)rng_range(0, 254);
        p->body.status.battery_mv = (uint16_t)rng_range(0, 65535);
        p->body.status.battery_pct = (uint8_t)rng_range(0, 255);
        p->body.status.rssi_dbm = (int8_t)rng_range(-128, 127);
        p->body.status.dropped_samples = (uint32_t)rng_range(0, 4294967295LL);
        p->body.status.uptime_ms = (uint32_t)rng_range(0, 4294967295LL);
        p->body.status.temperature_cdeg = (int16_t)rng_range(-32768, 32767);
        break;
    }
}

/* One good frame: a golden vector or a random packet through the C encoder. Returns its encoded
 * length (without the delimiter). */
static size_t append_frame(void)
{
    bp_packet_t p;
    unsigned char wire[BP_MAX_WIRE_FRAME];
    size_t n;
    if (rng_range(0, 1)) {
        const golden_t *g = &golden[rng_range(0, (long long)n_golden - 1)];
        char err[200];
        bp_text_parse(g->fields, &p, err, sizeof err);
        append(g->wire, g->wire_len);
        n = g->wire_len;
    } else {
        random_packet(&p);
        n = bp_encode_wire(&p, wire, sizeof wire);
        append(wire, n);
    }
    if (n_expected < MAX_EXPECTED) {
        expected[n_expected] = p;
    }
    ++n_expected;
    return n - 1;
}

static void collect(const bp_packet_t *p, void *ctx)
{
    (void)ctx;
    if (n_got < MAX_EXPECTED) {
        got[n_got] = *p;
    }
    ++n_got;
}

static int stats_equal(const bp_decoder_stats_t *a, const bp_decoder_stats_t *b)
{
    return a->bytes_in == b->bytes_in && a->frames_ok == b->frames_ok && a->crc_errors == b->crc_errors &&
           a->cobs_errors == b->cobs_errors && a->length_errors == b->length_errors &&
           a->version_errors == b->version_errors && a->unknown_types == b->unknown_types &&
           a->oversize == b->oversize && a->resyncs == b->resyncs &&
           a->bytes_discarded == b->bytes_discarded && a->recovered == b->recovered;
}

static void test_stream(void)
{
    uint32_t want_garbage = 0, want_recovered = 0, want_oversize = 0, want_discarded = 0;
    uint32_t want_resyncs = 0;
    uint32_t want_named[8] = {0};
    const char *names[] = {"crc_errors", "cobs_errors", "length_errors", "version_errors", "unknown_types"};
    bp_decoder_stats_t first;

    memset(&first, 0, sizeof first);
    int chunking;
    size_t i;

    stream_len = 0;
    n_expected = 0;
    append((const unsigned char *)"\0", 1); /* a sender starts with 0x00 (section 2) */
    for (i = 0; i < 6000; ++i) {
        long long kind = rng_range(0, 99);
        size_t g;
        if (kind < 55) {
            append_frame();
        } else if (kind < 65) { /* garbage, then a delimiter: one rejected piece */
            g = (size_t)rng_range(1, 200);
            append_garbage(g);
            append((const unsigned char *)"\0", 1);
            ++want_garbage;
            ++want_resyncs;
            want_discarded += (uint32_t)g + 1u;
        } else if (kind < 77) { /* garbage running straight into a frame: recovered */
            g = (size_t)rng_range(1, BP_MAX_ENCODED_FRAME - 30);
            append_garbage(g);
            append_frame();
            ++want_recovered;
            ++want_resyncs;
            want_discarded += (uint32_t)g;
        } else if (kind < 82) { /* idle delimiters */
            append((const unsigned char *)"\0\0\0", (size_t)rng_range(1, 3));
        } else if (kind < 86) { /* over-long run, then a delimiter */
            g = (size_t)rng_range(BP_MAX_ENCODED_FRAME + 1, 700);
            append_garbage(g);
            append((const unsigned char *)"\0", 1);
            ++want_oversize;
            ++want_resyncs;
            want_discarded += (uint32_t)g + 1u;
        } else if (kind < 90) { /* over-long run glued to a frame: counted and recovered */
            g = (size_t)rng_range(BP_MAX_ENCODED_FRAME - 10, 900);
            append_garbage(g);
            if (g + append_frame() > BP_MAX_ENCODED_FRAME) {
                ++want_oversize; /* the run (garbage + encoded frame) overflowed: counted once */
            }
            ++want_recovered;
            ++want_resyncs; /* at the overflow, or at the rejection of the whole piece */
            want_discarded += (uint32_t)g;
        } else { /* a frame a reader must reject */
            const bad_t *b = &bad[rng_range(0, (long long)n_bad - 1)];
            size_t k;
            append(b->wire, b->wire_len);
            ++want_resyncs;
            for (k = 0; k < 5; ++k) {
                if (strcmp(b->counter, names[k]) == 0) {
                    ++want_named[k];
                }
            }
            want_discarded += (uint32_t)b->wire_len;
        }
    }
    CHECK(stream_len <= STREAM_CAP && n_expected <= MAX_EXPECTED, "stream too long: %u", (unsigned)stream_len);
    if (stream_len > STREAM_CAP || n_expected > MAX_EXPECTED) {
        return;
    }

    for (chunking = 0; chunking < 6; ++chunking) {
        bp_decoder_t dec;
        size_t pos = 0;
        uint32_t bad_total;
        size_t k;
        bp_decoder_init(&dec);
        n_got = 0;
        while (pos < stream_len) {
            size_t chunk = chunking == 0   ? 1
                           : chunking == 1 ? stream_len
                           : chunking == 2 ? (size_t)rng_range(1, 8)
                           : chunking == 3 ? (size_t)rng_range(1, 64)
                           : chunking == 4 ? (size_t)rng_range(1, 1000)
                                           : (size_t)rng_range(0, 40);
            if (chunk > stream_len - pos) {
                chunk = stream_len - pos;
            }
            bp_decoder_feed(&dec, stream + pos, chunk, collect, NULL);
            pos += chunk;
            CHECK(bp_decoder_pending(&dec) <= BP_MAX_ENCODED_FRAME, "pending");
        }
        CHECK(n_got == n_expected, "chunking %d: %u frames, want %u", chunking, (unsigned)n_got,
              (unsigned)n_expected);
        for (k = 0; k < n_got && k < n_expected; ++k) {
            if (!bp_packet_equal(&got[k], &expected[k])) {
                char a[512], b[512];
                bp_text_format(&got[k], a, sizeof a);
                bp_text_format(&expected[k], b, sizeof b);
                CHECK(0, "chunking %d frame %u: got %s, want %s", chunking, (unsigned)k, a, b);
                break;
            }
        }
        bad_total = dec.stats.crc_errors + dec.stats.cobs_errors + dec.stats.length_errors +
                    dec.stats.version_errors + dec.stats.unknown_types;
        CHECK(dec.stats.bytes_in == stream_len, "bytes_in");
        CHECK(dec.stats.frames_ok == n_expected, "frames_ok %lu", (unsigned long)dec.stats.frames_ok);
        CHECK(dec.stats.recovered == want_recovered, "recovered %lu want %lu", (unsigned long)dec.stats.recovered,
              (unsigned long)want_recovered);
        CHECK(dec.stats.oversize == want_oversize, "oversize %lu want %lu", (unsigned long)dec.stats.oversize,
              (unsigned long)want_oversize);
        CHECK(dec.stats.resyncs == want_resyncs, "resyncs %lu want %lu", (unsigned long)dec.stats.resyncs,
              (unsigned long)want_resyncs);
        {
            uint32_t named_total = 0;
            for (k = 0; k < 5; ++k) {
                CHECK(counter_value(&dec.stats, names[k]) >= want_named[k], "%s", names[k]);
                named_total += want_named[k];
            }
            CHECK(bad_total == want_garbage + named_total, "rejections %lu want %lu", (unsigned long)bad_total,
                  (unsigned long)(want_garbage + named_total));
        }
        CHECK(dec.stats.bytes_discarded == want_discarded, "bytes_discarded %lu want %lu",
              (unsigned long)dec.stats.bytes_discarded, (unsigned long)want_discarded);
        CHECK(bp_decoder_pending(&dec) == 0, "pending at end");
        if (chunking == 0) {
            first = dec.stats;
        } else {
            CHECK(stats_equal(&first, &dec.stats), "chunking %d: counters differ from byte-at-a-time", chunking);
        }
    }
}

static void test_decoder_edges(void)
{
    bp_decoder_t dec;
    bp_packet_t p, out;
    unsigned char wire[BP_MAX_WIRE_FRAME];
    unsigned char junk[5000];
    size_t n, i;
    int frames = 0;

    /* Idle delimiters only: nothing counted. */
    bp_decoder_init(&dec);
    for (i = 0; i < 100; ++i) {
        frames += bp_decoder_push(&dec, 0, &out);
    }
    CHECK(frames == 0 && bp_decoder_frames_bad(&dec.stats) == 0 && dec.stats.resyncs == 0 &&
              dec.stats.bytes_discarded == 0,
          "idle");

    /* A long run with no delimiter, then a frame glued to its end (PROTOCOL.md section 2). */
    memset(&p, 0, sizeof p);
    p.type = BP_TYPE_SAMPLE;
    p.body.sample.sensor_id = 4;
    p.body.sample.seq = 10;
    p.body.sample.t_device_us = 1000;
    n = bp_encode_wire(&p, wire, sizeof wire);
    for (i = 0; i < sizeof junk; ++i) {
        junk[i] = rng_nonzero_byte();
    }
    bp_decoder_init(&dec);
    frames = (int)bp_decoder_feed(&dec, junk, sizeof junk, NULL, NULL);
    CHECK(bp_decoder_pending(&dec) == BP_MAX_ENCODED_FRAME, "pending capped");
    for (i = 0; i < n; ++i) {
        frames += bp_decoder_push(&dec, wire[i], &out);
    }
    CHECK(frames == 1 && bp_packet_equal(&out, &p), "recovered after 5000 junk bytes");
    CHECK(dec.stats.oversize == 1 && dec.stats.recovered == 1 && dec.stats.resyncs == 1 &&
              dec.stats.bytes_discarded == sizeof junk && bp_decoder_pending(&dec) == 0,
          "long run counters: oversize %lu discarded %lu", (unsigned long)dec.stats.oversize,
          (unsigned long)dec.stats.bytes_discarded);

    /* Exactly BP_MAX_ENCODED_FRAME bytes is not yet oversize; one more is. */
    bp_decoder_init(&dec);
    bp_decoder_feed(&dec, junk, BP_MAX_ENCODED_FRAME, NULL, NULL);
    CHECK(dec.stats.oversize == 0, "255 not oversize");
    bp_decoder_push(&dec, junk[0], &out);
    CHECK(dec.stats.oversize == 1 && dec.stats.bytes_discarded == 1, "256 oversize");
    bp_decoder_push(&dec, 0, &out);
    CHECK(dec.stats.oversize == 1 && dec.stats.bytes_discarded == 257 && dec.stats.resyncs == 1 &&
              bp_decoder_frames_bad(&dec.stats) == 1,
          "oversize then delimiter: discarded %lu", (unsigned long)dec.stats.bytes_discarded);

    /* Random bytes never crash and never leave more than a piece pending. */
    bp_decoder_init(&dec);
    for (i = 0; i < 200000; ++i) {
        unsigned char b = (unsigned char)(rng_range(0, 9) == 0 ? 0 : rng_range(0, 255));
        bp_decoder_push(&dec, b, &out);
    }
    CHECK(bp_decoder_pending(&dec) <= BP_MAX_ENCODED_FRAME && dec.stats.bytes_in == 200000, "random bytes");

    /* A frame whose bytes are flipped one at a time is always rejected, never delivered wrong. */
    for (i = 0; i + 1 < n; ++i) {
        unsigned bit;
        for (bit = 0; bit < 8; ++bit) {
            unsigned char copy[BP_MAX_WIRE_FRAME];
            memcpy(copy, wire, n);
            copy[i] ^= (unsigned char)(1u << bit);
            bp_decoder_init(&dec);
            frames = (int)bp_decoder_feed(&dec, copy, n, NULL, NULL);
            if (copy[i] == 0) {
                /* A flip to 0x00 splits the frame in two pieces: both rejected. */
                CHECK(frames == 0, "split frame delivered");
            } else {
                CHECK(frames == 0 && bp_decoder_frames_bad(&dec.stats) >= 1, "flip %u/%u delivered",
                      (unsigned)i, bit);
            }
        }
    }
}

/* ---- scaling (PROTOCOL.md section 6) --------------------------------------------------------- */

static void test_scaling(void)
{
    int c;
    /* MPU-6050 at +-2 g: 16384 LSB/g. */
    CHECK(bp_acc_counts_to_mg(16384, 2) == 1000, "16384 @2g");
    CHECK(bp_acc_counts_to_mg(2048, 16) == 1000, "2048 @16g");
    CHECK(bp_acc_counts_to_mg(-32768, 16) == -16000, "-32768 @16g");
    CHECK(bp_acc_counts_to_mg(32767, 16) == 16000, "32767 @16g = 15999.5 mg: %ld", (long)bp_acc_counts_to_mg(32767, 16));
    CHECK(bp_acc_counts_to_mm_s2(16384, 2) == 9807, "1 g = 9806.65 mm/s^2 -> 9807");
    CHECK(bp_acc_counts_to_mm_s2(-16384, 2) == -9807, "-1 g");
    CHECK(bp_acc_mm_s2_to_counts(9807, 2) == 16385, "9807 mm/s^2 @2g = 16384.6 counts: %d", bp_acc_mm_s2_to_counts(9807, 2));
    CHECK(bp_gyr_counts_to_mdps(131, 250) == 999, "131 LSB/dps @250: %ld", (long)bp_gyr_counts_to_mdps(131, 250));
    CHECK(bp_gyr_counts_to_mdps(-32768, 2000) == -2000000, "-FS gyro");
    CHECK(bp_gyr_counts_to_mrad_s(32767, 2000) == 34906, "2000 dps = 34906.6 mrad/s: %ld",
          (long)bp_gyr_counts_to_mrad_s(32767, 2000));
    CHECK(bp_gyr_counts_to_mrad_s(-32768, 2000) == -34907, "-2000 dps = -34906.59 mrad/s: %ld",
          (long)bp_gyr_counts_to_mrad_s(-32768, 2000));
    CHECK(bp_gyr_mrad_s_to_counts(1000, 2000) == 939, "1 rad/s @2000dps = 938.7 counts: %d",
          bp_gyr_mrad_s_to_counts(1000, 2000));
    /* AK09916 0.15 uT/LSB rescaled onto the announced +-4912 uT (section 6). */
    CHECK(bp_mag_nT_to_counts(150 * 32752, 4912) == 32767, "mag saturates");
    CHECK(bp_mag_nT_to_counts(150 * 1000, 4912) == 1001, "1000 LSB -> %d", bp_mag_nT_to_counts(150 * 1000, 4912));
    CHECK(bp_mag_counts_to_nT(1, 4912) == 150, "1 count @4912 uT = 149.9 nT");
    /* Saturation and zero full scale. */
    CHECK(bp_acc_mg_to_counts(20000, 16) == 32767 && bp_acc_mg_to_counts(-20000, 16) == -32768, "sat");
    CHECK(bp_acc_mg_to_counts(2147483647, 16) == 32767 && bp_acc_mg_to_counts(-2147483647 - 1, 16) == -32768,
          "sat extremes");
    CHECK(bp_gyr_mrad_s_to_counts(2147483647, 1) == 32767, "sat mrad");
    CHECK(bp_acc_mm_s2_to_counts(-2147483647 - 1, 65535) == -32768, "sat mm");
    CHECK(bp_milli_to_counts(5, 0) == 0 && bp_counts_to_milli(100, 0) == 0, "zero full scale");
    /* Round trip counts -> milli -> counts within one count, for every count at several scales. */
    for (c = -32768; c <= 32767; c += 7) {
        int back = bp_acc_mg_to_counts(bp_acc_counts_to_mg((int16_t)c, 16), 16);
        int back2 = bp_gyr_mdps_to_counts(bp_gyr_counts_to_mdps((int16_t)c, 250), 250);
        if (abs(back - c) > 1 || back2 != c) {
            CHECK(0, "round trip %d -> %d / %d", c, back, back2);
            break;
        }
    }
    ++checks;
}

/* ---- node helpers ------------------------------------------------------------------------------ */

typedef struct {
    unsigned hello, status, sample, sample_mag;
    uint16_t last_seq;
    int seq_ok;
    uint32_t last_dropped;
    uint32_t last_uptime;
} node_log_t;

static void node_cb(const bp_packet_t *p, void *ctx)
{
    node_log_t *log = (node_log_t *)ctx;
    switch (p->type) {
    case BP_TYPE_HELLO:
        ++log->hello;
        break;
    case BP_TYPE_STATUS:
        ++log->status;
        log->last_dropped = p->body.status.dropped_samples;
        log->last_uptime = p->body.status.uptime_ms;
        break;
    default:
        if (p->type == BP_TYPE_SAMPLE_MAG) {
            ++log->sample_mag;
        } else {
            ++log->sample;
        }
        if (log->sample + log->sample_mag > 1 && p->body.sample.seq != (uint16_t)(log->last_seq + 1u)) {
            log->seq_ok = 0;
        }
        log->last_seq = p->body.sample.seq;
        break;
    }
}

static void test_node(void)
{
    bp_node_t node;
    bp_hello_t hello;
    bp_decoder_t dec;
    node_log_t log;
    unsigned char buf[BP_MAX_WIRE_FRAME];
    int16_t acc[3] = {1, 2, 3}, gyr[3] = {-1, -2, -3}, mag[3] = {7, 8, 9};
    uint32_t t_us;
    const uint32_t start_ms = 4294960000u; /* millis() wraps during the run */
    size_t n;
    bp_node_health_t health = {3900, 0, BP_RSSI_UNKNOWN, 2500};
    uint8_t address[BP_RADIO_ADDRESS_WIDTH];

    memset(&hello, 0, sizeof hello);
    hello.sensor_id = 3;
    hello.imu_model = BP_IMU_ICM20948;
    hello.flags = BP_HELLO_FLAG_HAS_MAG;
    hello.odr_hz = 200;
    bp_node_init(&node, &hello, start_ms);
    bp_decoder_init(&dec);
    memset(&log, 0, sizeof log);
    log.seq_ok = 1;
    health.battery_pct = bp_battery_pct_lipo(health.battery_mv);
    /* 10.2 s at 200 Hz, the main loop polled every 5 ms. */
    for (t_us = 0; t_us < 10200000u; t_us += 5000u) {
        uint32_t now_ms = start_ms + t_us / 1000u;
        n = bp_node_sample_frame(&node, t_us, acc, gyr, mag, buf, sizeof buf);
        CHECK(n == 31, "sample_mag frame %u", (unsigned)n);
        bp_decoder_feed(&dec, buf, n, node_cb, &log);
        while ((n = bp_node_periodic_frame(&node, now_ms, &health, buf, sizeof buf)) != 0) {
            bp_decoder_feed(&dec, buf, n, node_cb, &log);
        }
    }
    CHECK(log.hello == 6, "HELLO at 0, 2, 4, 6, 8, 10 s: %u", log.hello);
    CHECK(log.status == 10, "STATUS every second: %u", log.status);
    CHECK(log.sample_mag == 2040 && log.sample == 0 && log.seq_ok, "samples %u seq_ok %d", log.sample_mag,
          log.seq_ok);
    CHECK(log.last_uptime == 10000, "uptime %lu", (unsigned long)log.last_uptime);
    CHECK(bp_decoder_frames_bad(&dec.stats) == 0, "node frames all good");
    /* Missed and failed samples show as dropped and as a seq gap. */
    bp_node_missed(&node, 3);
    bp_node_send_failed(&node);
    CHECK(node.dropped_samples == 4 && node.next_seq == (uint16_t)(2040 + 3), "dropped");
    /* Battery helpers. */
    /* 1 M / 270 k divider, 1.1 V reference: 831 counts = 892.7 mV at the pin = 4198.9 mV. */
    CHECK(bp_battery_mv_from_adc(831, 1024, 1100, 1000000, 270000) == 4199, "adc divider %u",
          bp_battery_mv_from_adc(831, 1024, 1100, 1000000, 270000));
    CHECK(bp_battery_mv_from_pin_mv(2100, 100000, 100000) == 4200, "pin mv");
    CHECK(bp_battery_pct_lipo(4200) == 100 && bp_battery_pct_lipo(3300) == 0 && bp_battery_pct_lipo(0) == 255 &&
              bp_battery_pct_lipo(3820) == 50 && bp_battery_pct_lipo(5000) == 100,
          "lipo pct");
    /* Radio addresses: pipes of one group differ only in the first (least significant) byte. */
    bp_radio_address(1, 0, address);
    CHECK(address[0] == 0xC1 && address[1] == '1' && address[4] == 'd', "address");
    {
        uint8_t other[BP_RADIO_ADDRESS_WIDTH];
        bp_radio_address(1, 5, other);
        CHECK(other[0] == 0xC6 && memcmp(address + 1, other + 1, 4) == 0, "pipes share 4 bytes");
    }
    /* Receiver relay: unchanged, with a delimiter added only when missing. */
    {
        unsigned char out[40];
        CHECK(bp_relay_payload(golden[0].wire, golden[0].wire_len, out, sizeof out) == golden[0].wire_len &&
                  memcmp(out, golden[0].wire, golden[0].wire_len) == 0,
              "relay unchanged");
        CHECK(bp_relay_payload((const uint8_t *)"\x03\x01\x02", 3, out, sizeof out) == 4 && out[3] == 0,
              "relay adds delimiter");
        CHECK(bp_relay_payload(out, 0, out, sizeof out) == 0, "relay empty");
    }
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "../../tests/vectors";
    if (load_vectors(dir) != 0) {
        fprintf(stderr, "could not read the vectors in %s\n", dir);
        return 2;
    }
    test_crc();
    test_cobs();
    test_golden();
    test_bad_frames();
    test_stream();
    test_decoder_edges();
    test_scaling();
    test_node();
    printf("test_protocol: %d checks, %d failed (%u golden vectors, %u bad frames)\n", checks, failures,
           (unsigned)n_golden, (unsigned)n_bad);
    return failures == 0 ? 0 : 1;
}
