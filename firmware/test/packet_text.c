/* Text form of packets for the host tests and helpers (see packet_text.h). */
#include "packet_text.h"

#include <ctype.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_TOKENS 16
#define MAX_TOKEN 64

static void set_err(char *err, size_t cap, const char *fmt, ...)
{
    va_list ap;
    if (err == NULL || cap == 0) {
        return;
    }
    va_start(ap, fmt);
    vsnprintf(err, cap, fmt, ap);
    va_end(ap);
}

const char *bp_type_name(unsigned type)
{
    switch (type) {
    case BP_TYPE_HELLO:
        return "HELLO";
    case BP_TYPE_SAMPLE:
        return "SAMPLE";
    case BP_TYPE_SAMPLE_MAG:
        return "SAMPLE_MAG";
    case BP_TYPE_STATUS:
        return "STATUS";
    default:
        return NULL;
    }
}

/* One integer in [lo, hi], the whole string. */
static int parse_int(const char *text, long long lo, long long hi, long long *out)
{
    char *end = NULL;
    long long v;
    if (*text == '\0') {
        return -1;
    }
    errno = 0;
    v = strtoll(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
}

/* n integers in [lo, hi] separated by `sep`. */
static int parse_list(const char *text, char sep, int n, long long lo, long long hi, long long *out)
{
    char buf[MAX_TOKEN];
    char *p = buf;
    int i;
    if (strlen(text) >= sizeof buf) {
        return -1;
    }
    strcpy(buf, text);
    for (i = 0; i < n; ++i) {
        char *next = strchr(p, sep);
        if (i < n - 1) {
            if (next == NULL) {
                return -1;
            }
            *next = '\0';
        } else if (next != NULL) {
            return -1;
        }
        if (parse_int(p, lo, hi, &out[i]) != 0) {
            return -1;
        }
        p = next ? next + 1 : p;
    }
    return 0;
}

typedef struct {
    const char *key;
    int count;          /* integers in the value: 1, or 3 for a triple / version */
    char sep;           /* separator when count is 3 */
    long long lo, hi;   /* allowed range of each integer */
    int optional;
} field_spec;

static const field_spec hello_fields[] = {
    {"sensor_id", 1, 0, 0, 255, 0},       {"imu_model", 1, 0, 0, 255, 0},
    {"acc_range_g", 1, 0, 0, 255, 0},     {"gyr_range_dps", 1, 0, 0, 65535, 0},
    {"mag_range_uT", 1, 0, 0, 65535, 0},  {"odr_hz", 1, 0, 0, 65535, 0},
    {"firmware", 3, '.', 0, 255, 0},      {"uid", 1, 0, 0, 4294967295LL, 0},
    {"has_mag", 1, 0, 0, 1, 0},           {"flags", 1, 0, 0, 255, 1},
};
static const field_spec sample_fields[] = {
    {"sensor_id", 1, 0, 0, 255, 0},        {"seq", 1, 0, 0, 65535, 0},
    {"t_device_us", 1, 0, 0, 4294967295LL, 0}, {"acc", 3, ',', -32768, 32767, 0},
    {"gyr", 3, ',', -32768, 32767, 0},     {"mag", 3, ',', -32768, 32767, 0},
};
static const field_spec status_fields[] = {
    {"sensor_id", 1, 0, 0, 255, 0},            {"battery_mv", 1, 0, 0, 65535, 0},
    {"battery_pct", 1, 0, 0, 255, 0},          {"rssi_dbm", 1, 0, -128, 127, 0},
    {"dropped_samples", 1, 0, 0, 4294967295LL, 0}, {"uptime_ms", 1, 0, 0, 4294967295LL, 0},
    {"temperature_cdeg", 1, 0, -32768, 32767, 0},
};

int bp_text_parse(const char *line, bp_packet_t *out, char *err, size_t err_cap)
{
    char tokens[MAX_TOKENS][MAX_TOKEN];
    int ntok = 0;
    const char *p = line;
    const field_spec *spec;
    int nspec;
    long long values[16][3];
    int seen[16];
    int i;
    unsigned type;

    /* Split on whitespace. */
    while (*p) {
        size_t len = 0;
        while (*p && isspace((unsigned char)*p)) {
            ++p;
        }
        if (!*p) {
            break;
        }
        if (ntok == MAX_TOKENS) {
            set_err(err, err_cap, "too many fields");
            return -1;
        }
        while (p[len] && !isspace((unsigned char)p[len])) {
            ++len;
        }
        if (len >= MAX_TOKEN) {
            set_err(err, err_cap, "field too long: %.20s...", p);
            return -1;
        }
        memcpy(tokens[ntok], p, len);
        tokens[ntok][len] = '\0';
        ++ntok;
        p += len;
    }
    if (ntok == 0) {
        set_err(err, err_cap, "empty line");
        return -1;
    }
    if (strcmp(tokens[0], "HELLO") == 0) {
        type = BP_TYPE_HELLO;
        spec = hello_fields;
        nspec = (int)(sizeof hello_fields / sizeof hello_fields[0]);
    } else if (strcmp(tokens[0], "SAMPLE") == 0 || strcmp(tokens[0], "SAMPLE_MAG") == 0) {
        type = tokens[0][6] == '_' ? BP_TYPE_SAMPLE_MAG : BP_TYPE_SAMPLE;
        spec = sample_fields;
        nspec = (int)(sizeof sample_fields / sizeof sample_fields[0]);
    } else if (strcmp(tokens[0], "STATUS") == 0) {
        type = BP_TYPE_STATUS;
        spec = status_fields;
        nspec = (int)(sizeof status_fields / sizeof status_fields[0]);
    } else {
        set_err(err, err_cap, "unknown packet type '%s' (HELLO, SAMPLE, SAMPLE_MAG, STATUS)", tokens[0]);
        return -1;
    }
    memset(seen, 0, sizeof seen);
    for (i = 1; i < ntok; ++i) {
        char *eq = strchr(tokens[i], '=');
        int k;
        if (eq == NULL) {
            set_err(err, err_cap, "expected key=value, found '%s'", tokens[i]);
            return -1;
        }
        *eq = '\0';
        for (k = 0; k < nspec; ++k) {
            if (strcmp(spec[k].key, tokens[i]) == 0) {
                break;
            }
        }
        if (k == nspec || (type == BP_TYPE_SAMPLE && strcmp(tokens[i], "mag") == 0)) {
            set_err(err, err_cap, "unknown field '%s' for %s", tokens[i], tokens[0]);
            return -1;
        }
        if (seen[k]) {
            set_err(err, err_cap, "field '%s' given twice", tokens[i]);
            return -1;
        }
        seen[k] = 1;
        if (spec[k].count == 1 ? parse_int(eq + 1, spec[k].lo, spec[k].hi, values[k])
                               : parse_list(eq + 1, spec[k].sep, 3, spec[k].lo, spec[k].hi, values[k])) {
            set_err(err, err_cap, "bad value '%s' for %s (range %lld..%lld%s)", eq + 1, spec[k].key,
                    spec[k].lo, spec[k].hi, spec[k].count == 3 ? ", three values" : "");
            return -1;
        }
    }
    for (i = 0; i < nspec; ++i) {
        int needed = !spec[i].optional && !(type == BP_TYPE_SAMPLE && strcmp(spec[i].key, "mag") == 0);
        if (needed && !seen[i]) {
            set_err(err, err_cap, "missing field '%s' for %s", spec[i].key, tokens[0]);
            return -1;
        }
    }

    memset(out, 0, sizeof *out);
    out->type = (uint8_t)type;
    if (type == BP_TYPE_HELLO) {
        bp_hello_t *h = &out->body.hello;
        h->sensor_id = (uint8_t)values[0][0];
        h->imu_model = (uint8_t)values[1][0];
        h->acc_range_g = (uint8_t)values[2][0];
        h->gyr_range_dps = (uint16_t)values[3][0];
        h->mag_range_uT = (uint16_t)values[4][0];
        h->odr_hz = (uint16_t)values[5][0];
        h->fw_major = (uint8_t)values[6][0];
        h->fw_minor = (uint8_t)values[6][1];
        h->fw_patch = (uint8_t)values[6][2];
        h->uid = (uint32_t)values[7][0];
        h->flags = seen[9] ? (uint8_t)values[9][0] : 0u;
        if (values[8][0]) {
            h->flags = (uint8_t)(h->flags | BP_HELLO_FLAG_HAS_MAG);
        } else {
            h->flags = (uint8_t)(h->flags & ~BP_HELLO_FLAG_HAS_MAG);
        }
    } else if (type == BP_TYPE_STATUS) {
        bp_status_t *s = &out->body.status;
        s->sensor_id = (uint8_t)values[0][0];
        s->battery_mv = (uint16_t)values[1][0];
        s->battery_pct = (uint8_t)values[2][0];
        s->rssi_dbm = (int8_t)values[3][0];
        s->dropped_samples = (uint32_t)values[4][0];
        s->uptime_ms = (uint32_t)values[5][0];
        s->temperature_cdeg = (int16_t)values[6][0];
    } else {
        bp_sample_t *s = &out->body.sample;
        int axis;
        s->sensor_id = (uint8_t)values[0][0];
        s->seq = (uint16_t)values[1][0];
        s->t_device_us = (uint32_t)values[2][0];
        for (axis = 0; axis < 3; ++axis) {
            s->acc[axis] = (int16_t)values[3][axis];
            s->gyr[axis] = (int16_t)values[4][axis];
            s->mag[axis] = type == BP_TYPE_SAMPLE_MAG ? (int16_t)values[5][axis] : 0;
        }
    }
    return 0;
}

int bp_text_format(const bp_packet_t *packet, char *buf, size_t cap)
{
    int n = -1;
    switch (packet->type) {
    case BP_TYPE_HELLO: {
        const bp_hello_t *h = &packet->body.hello;
        n = snprintf(buf, cap,
                     "HELLO sensor_id=%u imu_model=%u acc_range_g=%u gyr_range_dps=%u mag_range_uT=%u "
                     "odr_hz=%u firmware=%u.%u.%u uid=%lu has_mag=%u",
                     h->sensor_id, h->imu_model, h->acc_range_g, h->gyr_range_dps, h->mag_range_uT,
                     h->odr_hz, h->fw_major, h->fw_minor, h->fw_patch, (unsigned long)h->uid,
                     (unsigned)(h->flags & BP_HELLO_FLAG_HAS_MAG));
        if (n >= 0 && (size_t)n < cap && (h->flags & ~BP_HELLO_FLAG_HAS_MAG)) {
            int m = snprintf(buf + n, cap - (size_t)n, " flags=%u", h->flags);
            n = m < 0 ? -1 : n + m;
        }
        break;
    }
    case BP_TYPE_SAMPLE:
    case BP_TYPE_SAMPLE_MAG: {
        const bp_sample_t *s = &packet->body.sample;
        n = snprintf(buf, cap, "%s sensor_id=%u seq=%u t_device_us=%lu acc=%d,%d,%d gyr=%d,%d,%d",
                     packet->type == BP_TYPE_SAMPLE ? "SAMPLE" : "SAMPLE_MAG", s->sensor_id, s->seq,
                     (unsigned long)s->t_device_us, s->acc[0], s->acc[1], s->acc[2], s->gyr[0], s->gyr[1],
                     s->gyr[2]);
        if (n >= 0 && (size_t)n < cap && packet->type == BP_TYPE_SAMPLE_MAG) {
            int m = snprintf(buf + n, cap - (size_t)n, " mag=%d,%d,%d", s->mag[0], s->mag[1], s->mag[2]);
            n = m < 0 ? -1 : n + m;
        }
        break;
    }
    case BP_TYPE_STATUS: {
        const bp_status_t *s = &packet->body.status;
        n = snprintf(buf, cap,
                     "STATUS sensor_id=%u battery_mv=%u battery_pct=%u rssi_dbm=%d dropped_samples=%lu "
                     "uptime_ms=%lu temperature_cdeg=%d",
                     s->sensor_id, s->battery_mv, s->battery_pct, s->rssi_dbm,
                     (unsigned long)s->dropped_samples, (unsigned long)s->uptime_ms, s->temperature_cdeg);
        break;
    }
    default:
        break;
    }
    if (n < 0 || (size_t)n >= cap) {
        return -1;
    }
    return n;
}

int bp_packet_equal(const bp_packet_t *a, const bp_packet_t *b)
{
    int axis;
    if (a->type != b->type) {
        return 0;
    }
    switch (a->type) {
    case BP_TYPE_HELLO: {
        const bp_hello_t *x = &a->body.hello, *y = &b->body.hello;
        return x->sensor_id == y->sensor_id && x->imu_model == y->imu_model &&
               x->acc_range_g == y->acc_range_g && x->flags == y->flags &&
               x->gyr_range_dps == y->gyr_range_dps && x->mag_range_uT == y->mag_range_uT &&
               x->odr_hz == y->odr_hz && x->fw_major == y->fw_major && x->fw_minor == y->fw_minor &&
               x->fw_patch == y->fw_patch && x->uid == y->uid;
    }
    case BP_TYPE_SAMPLE:
    case BP_TYPE_SAMPLE_MAG: {
        const bp_sample_t *x = &a->body.sample, *y = &b->body.sample;
        if (x->sensor_id != y->sensor_id || x->seq != y->seq || x->t_device_us != y->t_device_us) {
            return 0;
        }
        for (axis = 0; axis < 3; ++axis) {
            if (x->acc[axis] != y->acc[axis] || x->gyr[axis] != y->gyr[axis]) {
                return 0;
            }
            if (a->type == BP_TYPE_SAMPLE_MAG && x->mag[axis] != y->mag[axis]) {
                return 0;
            }
        }
        return 1;
    }
    case BP_TYPE_STATUS: {
        const bp_status_t *x = &a->body.status, *y = &b->body.status;
        return x->sensor_id == y->sensor_id && x->battery_mv == y->battery_mv &&
               x->battery_pct == y->battery_pct && x->rssi_dbm == y->rssi_dbm &&
               x->dropped_samples == y->dropped_samples && x->uptime_ms == y->uptime_ms &&
               x->temperature_cdeg == y->temperature_cdeg;
    }
    default:
        return 0;
    }
}

static int hex_nibble(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

long bp_hex_decode(const char *hex, unsigned char *out, size_t cap)
{
    size_t len = strlen(hex);
    size_t i;
    if (len % 2u != 0u || len / 2u > cap) {
        return -1;
    }
    for (i = 0; i < len / 2u; ++i) {
        int hi = hex_nibble(hex[2 * i]);
        int lo = hex_nibble(hex[2 * i + 1]);
        if (hi < 0 || lo < 0) {
            return -1;
        }
        out[i] = (unsigned char)(hi * 16 + lo);
    }
    return (long)(len / 2u);
}
