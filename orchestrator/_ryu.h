/* The shortest decimal digits of a double that read back as it, by Ulf Adams's Ryu algorithm
 * ("Ryu: fast float-to-string conversion", PLDI 2018): the digits Python's repr prints
 * (shortest, then nearest, ties to even), about ten times faster than CPython's dtoa and without
 * the GIL. ryu_d2d follows d2s.c of the reference implementation (github.com/ulfjack/ryu),
 * Copyright 2018 Ulf Adams, used here under the Boost Software License, Version 1.0
 * (https://www.boost.org/LICENSE_1_0.txt).
 *
 * The tables of 5**i and 2**j / 5**i (125-bit, two uint64 each) are computed by Python's exact
 * integers at import (orchestrator/rowtext.py) and handed over with set_tables(); until then,
 * and where the compiler has no 128-bit integers, ryu_ready is 0 and the caller uses dtoa. */
#include <stdint.h>
#include <string.h>

#define RYU_POW5_INV_BITCOUNT 125
#define RYU_POW5_BITCOUNT 125
#define RYU_POW5_INV_TABLE 342
#define RYU_POW5_TABLE 326

static uint64_t ryu_pow5_inv[RYU_POW5_INV_TABLE][2], ryu_pow5[RYU_POW5_TABLE][2];
static int ryu_ready = 0;

#ifdef __SIZEOF_INT128__
typedef unsigned __int128 ryu_u128;

static inline int32_t ryu_pow5bits(int32_t e) { return (int32_t)(((uint32_t)e * 1217359) >> 19) + 1; }
static inline uint32_t ryu_log10pow2(int32_t e) { return ((uint32_t)e * 78913) >> 18; }
static inline uint32_t ryu_log10pow5(int32_t e) { return ((uint32_t)e * 732923) >> 20; }

static inline uint32_t ryu_pow5factor(uint64_t v) {
    uint32_t count = 0;
    for (;; v /= 5, count++)
        if (v % 5 != 0) break;
    return count;
}
static inline int ryu_multiple_of_pow5(uint64_t v, uint32_t p) { return ryu_pow5factor(v) >= p; }
static inline int ryu_multiple_of_pow2(uint64_t v, uint32_t p) { return (v & ((1ull << p) - 1)) == 0; }

static inline uint64_t ryu_mulshift(uint64_t m, const uint64_t *mul, int32_t j) {
    ryu_u128 b0 = (ryu_u128)m * mul[0], b2 = (ryu_u128)m * mul[1];
    return (uint64_t)(((b0 >> 64) + b2) >> (j - 64));
}

/* v = m2 * 2**e2 (m2 the significand with its hidden bit): shortest digits `*digits` and the
 * power of ten `*exponent` with digits * 10**exponent reading back as v (d2s.c's d2d). */
static void ryu_d2d(uint64_t ieee_mantissa, uint32_t ieee_exponent, uint64_t *digits, int32_t *exponent) {
    int32_t e2;
    uint64_t m2;
    if (ieee_exponent == 0) {
        e2 = 1 - 1023 - 52 - 2;
        m2 = ieee_mantissa;
    } else {
        e2 = (int32_t)ieee_exponent - 1023 - 52 - 2;
        m2 = (1ull << 52) | ieee_mantissa;
    }
    const int accept_bounds = (m2 & 1) == 0;
    const uint64_t mv = 4 * m2;
    const uint32_t mm_shift = ieee_mantissa != 0 || ieee_exponent <= 1;
    uint64_t vr, vp, vm;
    int32_t e10;
    int vm_trailing_zeros = 0, vr_trailing_zeros = 0;
    if (e2 >= 0) {
        const uint32_t q = ryu_log10pow2(e2) - (e2 > 3);
        e10 = (int32_t)q;
        const int32_t k = RYU_POW5_INV_BITCOUNT + ryu_pow5bits((int32_t)q) - 1;
        const int32_t i = -e2 + (int32_t)q + k;
        vr = ryu_mulshift(4 * m2, ryu_pow5_inv[q], i);
        vp = ryu_mulshift(4 * m2 + 2, ryu_pow5_inv[q], i);
        vm = ryu_mulshift(4 * m2 - 1 - mm_shift, ryu_pow5_inv[q], i);
        if (q <= 21) {
            if (mv % 5 == 0) vr_trailing_zeros = ryu_multiple_of_pow5(mv, q);
            else if (accept_bounds) vm_trailing_zeros = ryu_multiple_of_pow5(mv - 1 - mm_shift, q);
            else vp -= ryu_multiple_of_pow5(mv + 2, q);
        }
    } else {
        const uint32_t q = ryu_log10pow5(-e2) - (-e2 > 1);
        e10 = (int32_t)q + e2;
        const int32_t i = -e2 - (int32_t)q;
        const int32_t k = ryu_pow5bits(i) - RYU_POW5_BITCOUNT;
        const int32_t j = (int32_t)q - k;
        vr = ryu_mulshift(4 * m2, ryu_pow5[i], j);
        vp = ryu_mulshift(4 * m2 + 2, ryu_pow5[i], j);
        vm = ryu_mulshift(4 * m2 - 1 - mm_shift, ryu_pow5[i], j);
        if (q <= 1) {
            vr_trailing_zeros = 1;
            if (accept_bounds) vm_trailing_zeros = mm_shift == 1;
            else --vp;
        } else if (q < 63) {
            vr_trailing_zeros = ryu_multiple_of_pow2(mv, q);
        }
    }
    int32_t removed = 0;
    uint8_t last_removed = 0;
    uint64_t output;
    if (vm_trailing_zeros || vr_trailing_zeros) {  /* the general case (rare) */
        for (; vp / 10 > vm / 10; removed++) {
            vm_trailing_zeros &= vm % 10 == 0;
            vr_trailing_zeros &= last_removed == 0;
            last_removed = (uint8_t)(vr % 10);
            vr /= 10; vp /= 10; vm /= 10;
        }
        if (vm_trailing_zeros) {
            for (; vm % 10 == 0; removed++) {
                vr_trailing_zeros &= last_removed == 0;
                last_removed = (uint8_t)(vr % 10);
                vr /= 10; vp /= 10; vm /= 10;
            }
        }
        if (vr_trailing_zeros && last_removed == 5 && vr % 2 == 0) last_removed = 4;  /* ...50..0: to even */
        output = vr + ((vr == vm && (!accept_bounds || !vm_trailing_zeros)) || last_removed >= 5);
    } else {  /* the common case */
        int round_up = 0;
        if (vp / 100 > vm / 100) {
            round_up = vr % 100 >= 50;
            vr /= 100; vp /= 100; vm /= 100;
            removed += 2;
        }
        for (; vp / 10 > vm / 10; removed++) {
            round_up = vr % 10 >= 5;
            vr /= 10; vp /= 10; vm /= 10;
        }
        output = vr + (vr == vm || round_up);
    }
    *digits = output;
    *exponent = e10 + removed;
}

/* The shortest digits of a finite a > 0 as characters into d (at most 17), their count, and the
 * decimal point's position: a = 0.d * 10**decpt. */
static int ryu_digits(double a, char *d, int *decpt) {
    uint64_t bits, out;
    int32_t e;
    memcpy(&bits, &a, sizeof bits);
    ryu_d2d(bits & ((1ull << 52) - 1), (uint32_t)((bits >> 52) & 0x7ff), &out, &e);
    char tmp[20];
    int n = 0;
    do { tmp[n++] = (char)('0' + out % 10); out /= 10; } while (out);
    for (int i = 0; i < n; i++) d[i] = tmp[n - 1 - i];
    *decpt = e + n;
    return n;
}
#endif
