/* CRC32C (Castagnoli) of a buffer, fast: the checksum of Zarr's ``crc32c`` codec, as ``google_crc32c.value``.
 *
 * Polynomial P = x^32 + 0x1EDC6F41 (bit-reflected: 0x82F63B78), initial value 0xFFFFFFFF, final xor 0xFFFFFFFF.
 * google_crc32c runs the SSE4.2 ``crc32`` instruction, about 8 bytes a cycle at best, and holds the GIL; this module
 * folds the buffer with carry-less multiplication as well, in parallel with crc32 chains (about 1.7 times that on
 * the project's AMD machines), and releases the GIL while it works on a large buffer, so that the threads decoding a
 * shard check their chunks in parallel.
 *
 * Paths, chosen once at import from what the CPU has (``__builtin_cpu_supports``), each compiled for its
 * instructions with ``__attribute__((target(...)))`` so that the module builds with the compiler's plain flags:
 *
 *   "vpclmul"   AVX2 + VPCLMULQDQ: eight 256-bit accumulators (256 bytes a round) and, on a buffer of 8 KiB or
 *               more, three crc32 chains in the same loop ("the fused path" below); 128-bit and crc32 for the end
 *   "pclmul"    PCLMULQDQ + SSE4.2: eight 128-bit accumulators (128 bytes a round), crc32 for the end
 *   "sse42"     the SSE4.2 crc32 instruction alone, 8 bytes at a time
 *   "portable"  slicing-by-8 tables, any CPU and any compiler
 *
 * ``value(buffer)`` uses the best; ``value_<path>(buffer)`` forces one (for the tests; RuntimeError where the CPU
 * lacks it); ``path`` names the one ``value`` uses and ``paths`` those this CPU can run.
 *
 * The mathematics (reflected bit order, as the crc32 instruction and Zarr use).
 *
 * Loaded little-endian, bit i of a 128-bit register R (i = 0..127; bit 0 is the first bit of the first byte) is the
 * coefficient of x^(127-i) in the polynomial R(x) that those 16 bytes are, counted from their end. With lo, hi its
 * 64-bit halves read the same way (bit j of a 64-bit half is the coefficient of x^(63-j)),
 *
 *     R(x) = x^64 lo(x) + hi(x).
 *
 * A CRC depends only on the message's polynomial modulo P, so a block R followed by D more bits of message can be
 * replaced by any F with F(x) = R(x) x^D (mod P), XORed into the block that starts D bits later ("folding"). With K
 * a polynomial of degree < 32 stored bit-reflected in the low 32 bits of a 64-bit lane (bit j: coefficient of
 * x^(31-j), i.e. the lane read as above is x^32 K(x)), the carry-less product of a 64-bit half h and that lane has
 * its bit j = XOR over a+b=j of h_a k_b; read as a 128-bit register it is
 *
 *     sum_j c_j x^(127-j) = x * h(x) * x^32 K(x) = x^33 h(x) K(x)     (degree <= 127: it fits).
 *
 * So   R(x) x^D = lo(x) x^(D+64) + hi(x) x^D = x^33 [lo(x) (x^(D+31) mod P) + hi(x) (x^(D-33) mod P)]   (mod P):
 *
 *     fold_D(R) = clmul(R.lo, k1) XOR clmul(R.hi, k2),   k1 = x^(D+31) mod P,  k2 = x^(D-33) mod P  (reflected),
 *
 * which is one PCLMULQDQ per half, with k1 in the constant's low lane and k2 in its high lane (immediates 0x00 and
 * 0x11). The constants are computed at import by ``xpow_mod`` (x^n mod P, reflected: multiplying by x is a right
 * shift, XOR 0x82F63B78 when the x^31 coefficient, bit 0, shifts out).
 *
 * The initial value: running the crc32 register from state s over a message equals running it from 0 over the
 * message with s XORed into its first 4 bytes, so s goes into the low 32 bits of the first block. The end: once the
 * buffer is folded into one 128-bit register R followed by a tail of t < 16 bytes, the message is congruent mod P to
 * the 16 + t bytes "R, tail", whose CRC from state 0 the crc32 instruction computes (two 8-byte steps for R, then
 * the tail) -- no Barrett reduction needed.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define POLY 0x82F63B78u /* P, bit-reflected, without its x^32 term */

/* Buffers at least this long are checked with the GIL released: below it, releasing and taking back the GIL would
 * cost more than the checksum (at tens of GB/s, 32 KiB take about a microsecond). */
#define RELEASE_GIL_BYTES 32768

typedef uint32_t (*crc_fn)(uint32_t crc, const uint8_t *p, size_t n);

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define HAVE_X86 1 /* the paths with crc32, PCLMULQDQ, VPCLMULQDQ; elsewhere only the portable one */
#endif

#ifdef HAVE_X86
/* x^n mod P, bit-reflected: bit 31 - i is the coefficient of x^i. */
static uint32_t xpow_mod(unsigned n) {
    uint32_t r = 0x80000000u; /* x^0 */
    while (n--) r = (r & 1u) ? (r >> 1) ^ POLY : r >> 1;
    return r;
}

/* a(x) b(x) x^33 mod P, reflected (the product mul33 below computes with one PCLMULQDQ and one crc32). */
static uint32_t mul33_portable(uint32_t a, uint32_t b) {
    uint32_t r = 0;
    for (int degree = 31; degree >= 0; degree--) { /* Horner over a's coefficients, highest degree first */
        r = (r & 1u) ? (r >> 1) ^ POLY : r >> 1;
        if (a & (0x80000000u >> degree)) r ^= b;
    }
    for (int i = 0; i < 33; i++) r = (r & 1u) ? (r >> 1) ^ POLY : r >> 1;
    return r;
}
#endif

/* ---- portable: slicing-by-8 -------------------------------------------------------------------------------------
 * table[0][b] is the CRC register after one byte b from state 0; table[k][b] the same byte followed by k zero bytes,
 * so eight bytes of input become eight independent table look-ups. */
static uint32_t table[8][256];

static void make_tables(void) {
    for (unsigned b = 0; b < 256; b++) {
        uint32_t c = b;
        for (int i = 0; i < 8; i++) c = (c & 1u) ? (c >> 1) ^ POLY : c >> 1;
        table[0][b] = c;
    }
    for (unsigned b = 0; b < 256; b++)
        for (int k = 1; k < 8; k++) table[k][b] = (table[k - 1][b] >> 8) ^ table[0][table[k - 1][b] & 0xFFu];
}

static uint32_t crc_portable(uint32_t crc, const uint8_t *p, size_t n) {
    while (n >= 8) {
        uint32_t a = crc ^ ((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24);
        uint32_t b = (uint32_t)p[4] | (uint32_t)p[5] << 8 | (uint32_t)p[6] << 16 | (uint32_t)p[7] << 24;
        crc = table[7][a & 0xFFu] ^ table[6][(a >> 8) & 0xFFu] ^ table[5][(a >> 16) & 0xFFu] ^ table[4][a >> 24] ^
              table[3][b & 0xFFu] ^ table[2][(b >> 8) & 0xFFu] ^ table[1][(b >> 16) & 0xFFu] ^ table[0][b >> 24];
        p += 8;
        n -= 8;
    }
    while (n--) crc = table[0][(crc ^ *p++) & 0xFFu] ^ (crc >> 8);
    return crc;
}

/* ---- x86-64: crc32, PCLMULQDQ, VPCLMULQDQ ------------------------------------------------------------------------ */
#ifdef HAVE_X86
#include <immintrin.h>

#define T_SSE42 __attribute__((target("sse4.2")))
#define T_PCLMUL __attribute__((target("sse4.2,pclmul")))
#define T_VPCLMUL __attribute__((target("sse4.2,pclmul,avx2,vpclmulqdq")))

/* Folding constants (see the top): lane 0 = x^(D+31) mod P, lane 1 = x^(D-33) mod P, for D = 128 .. 2048 bits. */
static uint64_t k128[2], k256[2], k512[2], k1024[2], k2048[2];

/* x_pow2[i] = x^(2^i - 33) mod P (reflected), for i >= 6: the factors of the shift constants of the fused path. */
static uint32_t x_pow2[64];

static void make_constants(void) {
    uint64_t *k[] = {k128, k256, k512, k1024, k2048};
    for (unsigned i = 0, d = 128; i < 5; i++, d *= 2) {
        k[i][0] = xpow_mod(d + 31);
        k[i][1] = xpow_mod(d - 33);
    }
    /* x^(2^(i+1) - 33) = x^33 * (x^(2^i - 33))^2: the same product mul33 computes. */
    x_pow2[6] = xpow_mod(64 - 33);
    for (int i = 6; i < 63; i++) x_pow2[i + 1] = mul33_portable(x_pow2[i], x_pow2[i]);
}

static inline uint64_t load64(const uint8_t *p) {
    uint64_t w;
    memcpy(&w, p, 8);
    return w;
}

static T_SSE42 uint32_t crc_sse42(uint32_t crc, const uint8_t *p, size_t n) {
    uint64_t c = crc;
    for (; n >= 8; p += 8, n -= 8) c = _mm_crc32_u64(c, load64(p));
    crc = (uint32_t)c;
    for (; n; p++, n--) crc = _mm_crc32_u8(crc, *p);
    return crc;
}

static T_PCLMUL inline __m128i fold128(__m128i x, __m128i k, __m128i next) {
    return _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x, k, 0x00), _mm_clmulepi64_si128(x, k, 0x11)), next);
}

#define LOAD128(p) _mm_loadu_si128((const __m128i *)(const void *)(p))

/* The end of both folding paths: x, followed by the n < 16 bytes at p. */
static T_PCLMUL uint32_t finish128(__m128i x, const uint8_t *p, size_t n) {
    uint64_t c = _mm_crc32_u64(0, (uint64_t)_mm_cvtsi128_si64(x));
    c = _mm_crc32_u64(c, (uint64_t)_mm_extract_epi64(x, 1));
    return crc_sse42((uint32_t)c, p, n);
}

static T_PCLMUL uint32_t crc_pclmul(uint32_t crc, const uint8_t *p, size_t n) {
    if (n < 256) return crc_sse42(crc, p, n);
    const __m128i k = LOAD128(k1024); /* 8 accumulators x 16 bytes: each folds 1024 bits forward */
    __m128i x0 = _mm_xor_si128(LOAD128(p), _mm_cvtsi32_si128((int)crc)), x1 = LOAD128(p + 16),
            x2 = LOAD128(p + 32), x3 = LOAD128(p + 48), x4 = LOAD128(p + 64), x5 = LOAD128(p + 80),
            x6 = LOAD128(p + 96), x7 = LOAD128(p + 112);
    for (p += 128, n -= 128; n >= 128; p += 128, n -= 128) {
        x0 = fold128(x0, k, LOAD128(p));
        x1 = fold128(x1, k, LOAD128(p + 16));
        x2 = fold128(x2, k, LOAD128(p + 32));
        x3 = fold128(x3, k, LOAD128(p + 48));
        x4 = fold128(x4, k, LOAD128(p + 64));
        x5 = fold128(x5, k, LOAD128(p + 80));
        x6 = fold128(x6, k, LOAD128(p + 96));
        x7 = fold128(x7, k, LOAD128(p + 112));
    }
    /* Eight into one, as a tree: by 512 bits, by 256, by 128. */
    const __m128i c512 = LOAD128(k512), c256 = LOAD128(k256), c128 = LOAD128(k128);
    x4 = fold128(x0, c512, x4);
    x5 = fold128(x1, c512, x5);
    x6 = fold128(x2, c512, x6);
    x7 = fold128(x3, c512, x7);
    x6 = fold128(x4, c256, x6);
    x7 = fold128(x5, c256, x7);
    x7 = fold128(x6, c128, x7);
    for (; n >= 16; p += 16, n -= 16) x7 = fold128(x7, c128, LOAD128(p));
    return finish128(x7, p, n);
}

static T_VPCLMUL inline __m256i fold256(__m256i x, __m256i k, __m256i next) {
    return _mm256_xor_si256(
        _mm256_xor_si256(_mm256_clmulepi64_epi128(x, k, 0x00), _mm256_clmulepi64_epi128(x, k, 0x11)), next);
}

#define LOAD256(p) _mm256_loadu_si256((const __m256i *)(const void *)(p))
#define BROADCAST(k) _mm256_broadcastsi128_si256(LOAD128(k)) /* the same constant in both 128-bit lanes */

static T_VPCLMUL uint32_t vpclmul_alone(uint32_t crc, const uint8_t *p, size_t n) {
    if (n < 512) return crc_pclmul(crc, p, n);
    const __m256i k = BROADCAST(k2048); /* 8 accumulators x 32 bytes: each lane folds 2048 bits forward */
    __m256i y0 = _mm256_xor_si256(LOAD256(p), _mm256_setr_epi32((int)crc, 0, 0, 0, 0, 0, 0, 0)),
            y1 = LOAD256(p + 32), y2 = LOAD256(p + 64), y3 = LOAD256(p + 96), y4 = LOAD256(p + 128),
            y5 = LOAD256(p + 160), y6 = LOAD256(p + 192), y7 = LOAD256(p + 224);
    for (p += 256, n -= 256; n >= 256; p += 256, n -= 256) {
        y0 = fold256(y0, k, LOAD256(p));
        y1 = fold256(y1, k, LOAD256(p + 32));
        y2 = fold256(y2, k, LOAD256(p + 64));
        y3 = fold256(y3, k, LOAD256(p + 96));
        y4 = fold256(y4, k, LOAD256(p + 128));
        y5 = fold256(y5, k, LOAD256(p + 160));
        y6 = fold256(y6, k, LOAD256(p + 192));
        y7 = fold256(y7, k, LOAD256(p + 224));
    }
    /* Eight into one, as a tree: by 1024 bits, by 512, by 256; then 32 bytes at a time. */
    const __m256i c1024 = BROADCAST(k1024), c512 = BROADCAST(k512), c256 = BROADCAST(k256);
    y4 = fold256(y0, c1024, y4);
    y5 = fold256(y1, c1024, y5);
    y6 = fold256(y2, c1024, y6);
    y7 = fold256(y3, c1024, y7);
    y6 = fold256(y4, c512, y6);
    y7 = fold256(y5, c512, y7);
    y7 = fold256(y6, c256, y7);
    for (; n >= 32; p += 32, n -= 32) y7 = fold256(y7, c256, LOAD256(p));
    /* Its two lanes into one (by 128 bits), and at most one more 16-byte block. */
    const __m128i c128 = LOAD128(k128);
    __m128i x = fold128(_mm256_castsi256_si128(y7), c128, _mm256_extracti128_si256(y7, 1));
    if (n >= 16) {
        x = fold128(x, c128, LOAD128(p));
        p += 16;
        n -= 16;
    }
    return finish128(x, p, n);
}

/* The fused path. The project's AMD EPYC (Zen 3) issues one (V)PCLMULQDQ every two cycles whatever its width (as
 * measured), so folding alone takes 2 x 2 cycles for 32 bytes, no faster than the crc32 instruction (8 bytes a
 * cycle over three chains, its latency being 3); but the two overlap in part (together about 13 bytes a cycle). So a long buffer is cut into four parts: A, of
 * 256 m bytes, folded by the eight 256-bit accumulators, and B1, B2, B3, of BR m bytes each, run through three
 * crc32 chains from state 0, in the same loop: 256 bytes of A and BR bytes of each B a round (ROUND bytes).
 *
 * The parts are joined by linearity: the CRC register after a message M from state s is s(x) x^(8|M|) XOR the
 * register after M from state 0, all mod P. Shifting a 32-bit register c by L bytes, c(x) x^(8L) mod P, is
 * mul33(c, x^(8L-33) mod P), where mul33(a, b) = crc32_u64(0, clmul(a, b)) = a(x) b(x) x^33 mod P: the carry-less
 * product of two reflected 32-bit values, read as a reflected 64-bit value, is x a(x) b(x) (as in fold), and the
 * crc32 instruction from state 0 maps a 64-bit value v to v(x) x^32 mod P. The constant x^(8L-33), 8L = 8 BR m, is
 * built from x_pow2: with u = x^(e-33) and x_pow2[i] = x^(2^i-33), mul33(u, x_pow2[i]) = x^(e+2^i-33). */
static T_PCLMUL inline uint32_t mul33(uint32_t a, uint32_t b) {
    __m128i product = _mm_clmulepi64_si128(_mm_cvtsi32_si128((int)a), _mm_cvtsi32_si128((int)b), 0x00);
    return (uint32_t)_mm_crc32_u64(0, (uint64_t)_mm_cvtsi128_si64(product));
}

/* x^(e-33) mod P for e a multiple of 64 (e >= 64). */
static T_PCLMUL uint32_t shift_constant(uint64_t e) {
    uint32_t u = 0;
    int first = 1;
    for (int i = 6; i < 64; i++) {
        if (!((e >> i) & 1u)) continue;
        u = first ? x_pow2[i] : mul33(u, x_pow2[i]);
        first = 0;
    }
    return u;
}

#define FUSED_MIN 8192 /* below it, the joins cost more than the crc32 chains save */
#define BR 72 /* bytes of each B a round: 72 x 3 against 256 measured best here (40 GB/s; 64 and 80: 39) */
#define ROUND (256 + 3 * BR)

/* BR bytes of each B, the three chains interleaved so that their latencies overlap. */
static T_SSE42 inline void crc_round(uint64_t *c1, uint64_t *c2, uint64_t *c3, const uint8_t *b1, const uint8_t *b2,
                                     const uint8_t *b3) {
    uint64_t d1 = *c1, d2 = *c2, d3 = *c3;
#pragma GCC unroll 16
    for (int j = 0; j < BR; j += 8) {
        d1 = _mm_crc32_u64(d1, load64(b1 + j));
        d2 = _mm_crc32_u64(d2, load64(b2 + j));
        d3 = _mm_crc32_u64(d3, load64(b3 + j));
    }
    *c1 = d1, *c2 = d2, *c3 = d3;
}

static T_VPCLMUL uint32_t crc_vpclmul(uint32_t crc, const uint8_t *p, size_t n) {
    if (n < FUSED_MIN) return vpclmul_alone(crc, p, n);
    const size_t m = n / ROUND, lb = BR * m;
    const uint8_t *b1 = p + 256 * m, *b2 = b1 + lb, *b3 = b2 + lb, *const end = b3 + lb;
    uint64_t c1 = 0, c2 = 0, c3 = 0;
    const __m256i k = BROADCAST(k2048);
    __m256i y0 = _mm256_xor_si256(LOAD256(p), _mm256_setr_epi32((int)crc, 0, 0, 0, 0, 0, 0, 0)),
            y1 = LOAD256(p + 32), y2 = LOAD256(p + 64), y3 = LOAD256(p + 96), y4 = LOAD256(p + 128),
            y5 = LOAD256(p + 160), y6 = LOAD256(p + 192), y7 = LOAD256(p + 224);
    for (size_t i = 1; i < m; i++) {
        p += 256;
        y0 = fold256(y0, k, LOAD256(p));
        y1 = fold256(y1, k, LOAD256(p + 32));
        y2 = fold256(y2, k, LOAD256(p + 64));
        y3 = fold256(y3, k, LOAD256(p + 96));
        y4 = fold256(y4, k, LOAD256(p + 128));
        y5 = fold256(y5, k, LOAD256(p + 160));
        y6 = fold256(y6, k, LOAD256(p + 192));
        y7 = fold256(y7, k, LOAD256(p + 224));
        crc_round(&c1, &c2, &c3, b1, b2, b3);
        b1 += BR;
        b2 += BR;
        b3 += BR;
    }
    crc_round(&c1, &c2, &c3, b1, b2, b3);
    /* A's eight accumulators into one, as in vpclmul_alone, and that one through crc32: A's register. */
    const __m256i c1024 = BROADCAST(k1024), c512 = BROADCAST(k512), c256 = BROADCAST(k256);
    y4 = fold256(y0, c1024, y4);
    y5 = fold256(y1, c1024, y5);
    y6 = fold256(y2, c1024, y6);
    y7 = fold256(y3, c1024, y7);
    y6 = fold256(y4, c512, y6);
    y7 = fold256(y5, c512, y7);
    y7 = fold256(y6, c256, y7);
    __m128i x = fold128(_mm256_castsi256_si128(y7), LOAD128(k128), _mm256_extracti128_si256(y7, 1));
    uint32_t s = finish128(x, end, 0);
    /* Then B1, B2, B3 joined on, and the rest from there. */
    const uint32_t shift = shift_constant(8 * (uint64_t)lb);
    s = mul33(s, shift) ^ (uint32_t)c1;
    s = mul33(s, shift) ^ (uint32_t)c2;
    s = mul33(s, shift) ^ (uint32_t)c3;
    return vpclmul_alone(s, end, n - ROUND * m); /* the rest: < ROUND bytes */
}
#endif

/* ---- the module ------------------------------------------------------------------------------------------------- */

enum { PORTABLE, SSE42, PCLMUL, VPCLMUL, N_PATHS };
static const char *const path_names[N_PATHS] = {"portable", "sse42", "pclmul", "vpclmul"};
static crc_fn path_fns[N_PATHS]; /* NULL where this CPU (or this build) lacks the path */
static int best_path;

static PyObject *compute(PyObject *data, int path) {
    crc_fn fn = path_fns[path];
    if (fn == NULL) {
        PyErr_Format(PyExc_RuntimeError, "this CPU cannot run the %s path of crc32c", path_names[path]);
        return NULL;
    }
    Py_buffer view;
    if (PyObject_GetBuffer(data, &view, PyBUF_SIMPLE) < 0) return NULL; /* any C-contiguous bytes-like object */
    uint32_t crc;
    if (view.len >= RELEASE_GIL_BYTES) {
        Py_BEGIN_ALLOW_THREADS crc = fn(0xFFFFFFFFu, (const uint8_t *)view.buf, (size_t)view.len);
        Py_END_ALLOW_THREADS
    } else {
        crc = fn(0xFFFFFFFFu, (const uint8_t *)view.buf, (size_t)view.len);
    }
    PyBuffer_Release(&view);
    return PyLong_FromUnsignedLong(crc ^ 0xFFFFFFFFu);
}

/* (module is unused: METH_O functions receive it.) */
static PyObject *value(PyObject *module, PyObject *data) { return compute(data, best_path); }
static PyObject *value_portable(PyObject *module, PyObject *data) { return compute(data, PORTABLE); }
static PyObject *value_sse42(PyObject *module, PyObject *data) { return compute(data, SSE42); }
static PyObject *value_pclmul(PyObject *module, PyObject *data) { return compute(data, PCLMUL); }
static PyObject *value_vpclmul(PyObject *module, PyObject *data) { return compute(data, VPCLMUL); }

static PyMethodDef methods[] = {
    {"value", value, METH_O,
     "value(data) -> int\n--\n\nCRC32C of a C-contiguous bytes-like object, as google_crc32c.value (the best path)."},
    {"value_portable", value_portable, METH_O, "value_portable(data) -> int\n--\n\nvalue() by the table path."},
    {"value_sse42", value_sse42, METH_O, "value_sse42(data) -> int\n--\n\nvalue() by the crc32 instruction alone."},
    {"value_pclmul", value_pclmul, METH_O, "value_pclmul(data) -> int\n--\n\nvalue() by 128-bit PCLMULQDQ."},
    {"value_vpclmul", value_vpclmul, METH_O, "value_vpclmul(data) -> int\n--\n\nvalue() by 256-bit VPCLMULQDQ."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "limmt.formats._crc32c",
    "CRC32C (Castagnoli) of a buffer by carry-less multiplication, as google_crc32c.value; see _crc32c.c.", -1,
    methods,
};

PyMODINIT_FUNC PyInit__crc32c(void) {
    make_tables();
    path_fns[PORTABLE] = crc_portable;
    best_path = PORTABLE;
#ifdef HAVE_X86
    make_constants();
    __builtin_cpu_init();
    if (__builtin_cpu_supports("sse4.2")) {
        path_fns[SSE42] = crc_sse42;
        best_path = SSE42;
        if (__builtin_cpu_supports("pclmul")) {
            path_fns[PCLMUL] = crc_pclmul;
            best_path = PCLMUL;
            /* libgcc reports AVX2 only where the OS saves the 256-bit registers. */
            if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("vpclmulqdq")) {
                path_fns[VPCLMUL] = crc_vpclmul;
                best_path = VPCLMUL;
            }
        }
    }
#endif
    PyObject *m = PyModule_Create(&module_def);
    if (m == NULL) return NULL;
    Py_ssize_t count = 0;
    for (int i = 0; i < N_PATHS; i++) count += path_fns[i] != NULL;
    PyObject *paths = PyTuple_New(count);
    for (int i = 0, j = 0; paths != NULL && i < N_PATHS; i++) {
        if (path_fns[i] == NULL) continue;
        PyObject *name = PyUnicode_FromString(path_names[i]);
        if (name == NULL) Py_CLEAR(paths);
        else PyTuple_SET_ITEM(paths, j++, name);
    }
    int failed = paths == NULL || PyModule_AddObjectRef(m, "paths", paths) < 0 ||
                 PyModule_AddStringConstant(m, "path", path_names[best_path]) < 0;
    Py_XDECREF(paths);
    if (failed) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
