/*
 * c_encode: packets as text in, wire bytes out, through the C encoder of firmware/common/.
 *
 *   c_encode [-x] [LINE...]
 *
 * Each LINE (or, with no LINE arguments, each line of standard input) is one packet in the
 * field syntax of tests/vectors/frames.txt, e.g.
 *
 *   SAMPLE sensor_id=2 seq=1 t_device_us=5000 acc=0,0,2048 gyr=1,-1,0
 *
 * (see packet_text.h). Blank lines and lines starting with '#' are skipped. The wire bytes,
 * COBS(raw frame) + 0x00 (PROTOCOL.md section 2), go to standard output back to back; with -x
 * each frame is written as one line of hex instead. Exit status 2 on the first bad line, with
 * its number and the reason on standard error.
 */
#include <stdio.h>
#include <string.h>

#include "bodypad_protocol.h"
#include "packet_text.h"

static int emit(const char *line, int as_hex, long number)
{
    bp_packet_t packet;
    unsigned char wire[BP_MAX_WIRE_FRAME];
    char err[256];
    size_t n, i;
    const char *p = line;
    while (*p == ' ' || *p == '\t') {
        ++p;
    }
    if (*p == '\0' || *p == '\n' || *p == '\r' || *p == '#') {
        return 0;
    }
    if (bp_text_parse(line, &packet, err, sizeof err) != 0) {
        fprintf(stderr, "c_encode: line %ld: %s\n", number, err);
        return -1;
    }
    n = bp_encode_wire(&packet, wire, sizeof wire);
    if (n == 0) {
        fprintf(stderr, "c_encode: line %ld: could not encode\n", number);
        return -1;
    }
    if (as_hex) {
        for (i = 0; i < n; ++i) {
            printf("%02x", wire[i]);
        }
        putchar('\n');
    } else if (fwrite(wire, 1, n, stdout) != n) {
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    int as_hex = 0;
    int first = 1;
    char line[4096];
    long number = 0;
    if (argc > 1 && strcmp(argv[1], "-x") == 0) {
        as_hex = 1;
        first = 2;
    }
    if (argc > first) {
        int i;
        for (i = first; i < argc; ++i) {
            if (emit(argv[i], as_hex, i - first + 1) != 0) {
                return 2;
            }
        }
        return fflush(stdout) == 0 ? 0 : 2;
    }
    while (fgets(line, sizeof line, stdin) != NULL) {
        ++number;
        if (strchr(line, '\n') == NULL && !feof(stdin)) {
            fprintf(stderr, "c_encode: line %ld: too long\n", number);
            return 2;
        }
        if (emit(line, as_hex, number) != 0) {
            return 2;
        }
    }
    return fflush(stdout) == 0 ? 0 : 2;
}
