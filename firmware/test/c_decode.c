/*
 * c_decode: a byte stream in, packets as text out, through the C streaming decoder of
 * firmware/common/.
 *
 *   c_decode [-c CHUNK] < stream
 *
 * Reads standard input in chunks of CHUNK bytes (default 4096; the result must not depend on it),
 * prints each decoded packet as one line in the field syntax of tests/vectors/frames.txt (see
 * packet_text.h), and finally one line
 *
 *   STATS bytes_in=N frames_ok=N crc_errors=N cobs_errors=N length_errors=N version_errors=N
 *         unknown_types=N oversize=N resyncs=N bytes_discarded=N recovered=N pending=N
 *
 * with the decoder's counters (the names of the Python Framer's FramerStats).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bodypad_protocol.h"
#include "packet_text.h"

static void print_packet(const bp_packet_t *packet, void *ctx)
{
    char text[512];
    (void)ctx;
    if (bp_text_format(packet, text, sizeof text) > 0) {
        puts(text);
    }
}

int main(int argc, char **argv)
{
    static bp_decoder_t dec;
    static unsigned char buf[65536];
    size_t chunk = 4096;
    size_t n;
    const bp_decoder_stats_t *s = &dec.stats;
    if (argc == 3 && strcmp(argv[1], "-c") == 0) {
        long v = strtol(argv[2], NULL, 10);
        if (v < 1 || v > (long)sizeof buf) {
            fprintf(stderr, "c_decode: -c takes 1..%u\n", (unsigned)sizeof buf);
            return 2;
        }
        chunk = (size_t)v;
    } else if (argc != 1) {
        fprintf(stderr, "usage: c_decode [-c CHUNK] < stream\n");
        return 2;
    }
    bp_decoder_init(&dec);
    while ((n = fread(buf, 1, chunk, stdin)) > 0) {
        bp_decoder_feed(&dec, buf, n, print_packet, NULL);
    }
    printf("STATS bytes_in=%lu frames_ok=%lu crc_errors=%lu cobs_errors=%lu length_errors=%lu "
           "version_errors=%lu unknown_types=%lu oversize=%lu resyncs=%lu bytes_discarded=%lu "
           "recovered=%lu pending=%lu\n",
           (unsigned long)s->bytes_in, (unsigned long)s->frames_ok, (unsigned long)s->crc_errors,
           (unsigned long)s->cobs_errors, (unsigned long)s->length_errors, (unsigned long)s->version_errors,
           (unsigned long)s->unknown_types, (unsigned long)s->oversize, (unsigned long)s->resyncs,
           (unsigned long)s->bytes_discarded, (unsigned long)s->recovered,
           (unsigned long)bp_decoder_pending(&dec));
    return ferror(stdin) ? 2 : 0;
}
