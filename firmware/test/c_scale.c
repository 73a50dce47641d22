/*
 * c_scale: the fixed-point scaling helpers of firmware/common/ (PROTOCOL.md section 6) on lines of
 * standard input, for checking against exact arithmetic:
 *
 *   FUNCTION VALUE FULL_SCALE
 *
 * FUNCTION is one of counts_to_milli, milli_to_counts, acc_counts_to_mm_s2, acc_mm_s2_to_counts,
 * gyr_counts_to_mrad_s, gyr_mrad_s_to_counts. One integer result per line on standard output.
 */
#include <stdio.h>
#include <string.h>

#include "bodypad_protocol.h"

int main(void)
{
    char name[64];
    long long value, full_scale;
    long number = 0;
    while (scanf("%63s %lld %lld", name, &value, &full_scale) == 3) {
        long result;
        ++number;
        if (full_scale < 0 || full_scale > 65535) {
            fprintf(stderr, "c_scale: line %ld: full scale out of 0..65535\n", number);
            return 2;
        }
        if (strcmp(name, "counts_to_milli") == 0) {
            result = (long)bp_counts_to_milli((int16_t)value, (uint16_t)full_scale);
        } else if (strcmp(name, "milli_to_counts") == 0) {
            result = bp_milli_to_counts((int32_t)value, (uint16_t)full_scale);
        } else if (strcmp(name, "acc_counts_to_mm_s2") == 0) {
            result = (long)bp_acc_counts_to_mm_s2((int16_t)value, (uint16_t)full_scale);
        } else if (strcmp(name, "acc_mm_s2_to_counts") == 0) {
            result = bp_acc_mm_s2_to_counts((int32_t)value, (uint16_t)full_scale);
        } else if (strcmp(name, "gyr_counts_to_mrad_s") == 0) {
            result = (long)bp_gyr_counts_to_mrad_s((int16_t)value, (uint16_t)full_scale);
        } else if (strcmp(name, "gyr_mrad_s_to_counts") == 0) {
            result = bp_gyr_mrad_s_to_counts((int32_t)value, (uint16_t)full_scale);
        } else {
            fprintf(stderr, "c_scale: line %ld: unknown function %s\n", number, name);
            return 2;
        }
        printf("%ld\n", result);
    }
    return 0;
}
