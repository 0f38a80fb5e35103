/* The exported reference generator at given times (tests/test_export_reference.py).
 * export_reference IN OUT: IN holds an int64 count n and n doubles (the times); OUT gets n jets of
 * AUVSIM_REFERENCE_NJET doubles, from two generators stepped interleaved (the second one initialised
 * after the first's fields were spoiled and restored by init: no state is shared). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "auvsim_reference.h"

int main(int argc, char **argv) {
    FILE *in, *out;
    long long n, i;
    double *t, *jet, other[AUVSIM_REFERENCE_NJET];
    auvsim_reference a, b;
    if (argc != 3 || !(in = fopen(argv[1], "rb")) || fread(&n, sizeof n, 1, in) != 1) return 2;
    t = malloc((size_t)n * sizeof *t);
    jet = malloc((size_t)n * AUVSIM_REFERENCE_NJET * sizeof *jet);
    if (!t || !jet || fread(t, sizeof *t, (size_t)n, in) != (size_t)n) return 2;
    fclose(in);
    memset(&b, 0xff, sizeof b);
    auvsim_reference_init(&a);
    auvsim_reference_init(&b);
    for (i = 0; i < n; i++) {
        auvsim_reference_jet(&a, t[i], jet + i * AUVSIM_REFERENCE_NJET);
        auvsim_reference_jet(&b, t[i], other);
        if (memcmp(other, jet + i * AUVSIM_REFERENCE_NJET, sizeof other) != 0) return 3;
    }
    if (!(out = fopen(argv[2], "wb"))) return 2;
    fwrite(jet, sizeof *jet, (size_t)(n * AUVSIM_REFERENCE_NJET), out);
    fclose(out);
    free(t);
    free(jet);
    return 0;
}
