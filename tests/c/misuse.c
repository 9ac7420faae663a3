/*
 * Misuse of the C interface: every case gets its documented status and a
 * message from hbond_last_error() that names the function and the
 * argument, and nothing crashes or changes state.
 *
 *   misuse
 *
 * Prints one line per case, "case | status | message", and exits 0 when
 * every case holds (1 with the failed case otherwise). Run under
 * AddressSanitizer as well by crates/hbond-capi/tests/c_programs.rs: a
 * double free or a foreign pointer must be refused, not touched.
 */
#include "hbond.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 3

static const char *YAML = "fabric: {directions: 30}\nnumerics: {threads: 1}\n";
static int cases = 0;

static const char *status_name(int s) {
    switch (s) {
    case HBOND_OK: return "HBOND_OK";
    case HBOND_ERR_NULL_POINTER: return "HBOND_ERR_NULL_POINTER";
    case HBOND_ERR_INVALID_ARGUMENT: return "HBOND_ERR_INVALID_ARGUMENT";
    case HBOND_ERR_PARSE: return "HBOND_ERR_PARSE";
    case HBOND_ERR_POINT_FAILURE: return "HBOND_ERR_POINT_FAILURE";
    case HBOND_ERR_CORRUPT_BUFFER: return "HBOND_ERR_CORRUPT_BUFFER";
    case HBOND_ERR_PANIC: return "HBOND_ERR_PANIC";
    case HBOND_ERR_NO_TRIAL: return "HBOND_ERR_NO_TRIAL";
    case HBOND_ERR_INVALID_HANDLE: return "HBOND_ERR_INVALID_HANDLE";
    case HBOND_ERR_BUSY: return "HBOND_ERR_BUSY";
    default: return "unknown status";
    }
}

/*
 * The case `name` returned `got`: it must be `want`, and the message must
 * contain each of the NULL-terminated `parts` (the function and the
 * argument), or be empty when `parts` is empty.
 */
static void expect(const char *name, int got, int want, const char *const *parts) {
    const char *msg = hbond_last_error();
    cases++;
    printf("%s | %s | %s\n", name, status_name(got), msg);
    if (got != want) {
        fprintf(stderr, "misuse: %s: status %s, expected %s (%s)\n", name, status_name(got),
                status_name(want), msg);
        exit(1);
    }
    if (!parts[0] && msg[0] != '\0') {
        fprintf(stderr, "misuse: %s: a message after a success: %s\n", name, msg);
        exit(1);
    }
    for (; *parts; parts++) {
        if (!strstr(msg, *parts)) {
            fprintf(stderr, "misuse: %s: the message lacks \"%s\": %s\n", name, *parts, msg);
            exit(1);
        }
    }
}

#define EXPECT(name, call, want, ...)                                                        \
    do {                                                                                     \
        static const char *const parts_[] = {__VA_ARGS__, NULL};                             \
        expect(name, (call), (want), parts_);                                                \
    } while (0)
#define EXPECT_OK(name, call)                                                                \
    do {                                                                                     \
        static const char *const none_[] = {NULL};                                           \
        expect(name, (call), HBOND_OK, none_);                                               \
    } while (0)

static void require(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "misuse: %s\n", what);
        exit(1);
    }
}

/* The committed stresses of `p` equal `before`, bit for bit. */
static void unchanged(hbond_points *p, const double *before, const char *after) {
    double now[3 * N];
    require(hbond_points_state(p, now, NULL, NULL) == HBOND_OK, "hbond_points_state");
    if (memcmp(now, before, sizeof now) != 0) {
        fprintf(stderr, "misuse: the committed state changed after %s\n", after);
        exit(1);
    }
}

int main(void) {
    hbond_points *p = NULL, *out = (hbond_points *)&cases;
    double de[3 * N], stress[3 * N], tangent[9 * N], committed[3 * N], f[N];
    double sentinel[3 * N];
    hbond_failure fr;
    uint8_t *buf = NULL, *flipped;
    size_t len = 0, n = 0;
    int i;
    const char *version = NULL;
    int stack_object = 0;

    /* hbond_points_new */
    EXPECT("new: NULL yaml", hbond_points_new(NULL, N, 1e5, &out), HBOND_ERR_NULL_POINTER,
           "hbond_points_new", "`yaml` is NULL");
    require(out == NULL, "*out is not NULL after an error");
    EXPECT("new: NULL out", hbond_points_new(YAML, N, 1e5, NULL), HBOND_ERR_NULL_POINTER,
           "hbond_points_new", "`out` is NULL");
    EXPECT("new: n = 0", hbond_points_new(YAML, 0, 1e5, &out), HBOND_ERR_INVALID_ARGUMENT,
           "hbond_points_new", "`n` = 0");
    EXPECT("new: n = SIZE_MAX", hbond_points_new(YAML, SIZE_MAX, 1e5, &out),
           HBOND_ERR_INVALID_ARGUMENT, "hbond_points_new", "`n` = ", "too many points");
    EXPECT("new: negative pressure", hbond_points_new(YAML, N, -1.0, &out),
           HBOND_ERR_INVALID_ARGUMENT, "hbond_points_new", "`pressure` = -1");
    EXPECT("new: NaN pressure", hbond_points_new(YAML, N, NAN, &out), HBOND_ERR_INVALID_ARGUMENT,
           "hbond_points_new", "`pressure` = NaN");
    EXPECT("new: garbage YAML", hbond_points_new("fabric: [directions: {", N, 1e5, &out),
           HBOND_ERR_PARSE, "hbond_points_new", "`yaml` is not valid", "line");
    require(out == NULL, "*out is not NULL after a parse error");
    EXPECT("new: YAML not a mapping", hbond_points_new("just some words", N, 1e5, &out),
           HBOND_ERR_PARSE, "`yaml` is not valid", "expected a mapping");
    EXPECT("new: misspelt key", hbond_points_new("materail: {radius: 1.0}", N, 1e5, &out),
           HBOND_ERR_PARSE, "`yaml` is not valid", "unknown key `materail`",
           "did you mean `material`?");
    EXPECT("new: a stage key", hbond_points_new("stages: []", N, 1e5, &out), HBOND_ERR_PARSE,
           "`yaml` is not valid", "unknown key `stages`");
    EXPECT("new: value out of range", hbond_points_new("fabric: {directions: 0}", N, 1e5, &out),
           HBOND_ERR_PARSE, "`yaml` is not valid", "`fabric.directions`");
    EXPECT("new: wrong type", hbond_points_new("material: {radius: big}", N, 1e5, &out),
           HBOND_ERR_PARSE, "`yaml` is not valid", "`material.radius`");
    EXPECT("new: not UTF-8", hbond_points_new("fabric: {directions: \xff}", N, 1e5, &out),
           HBOND_ERR_PARSE, "`yaml` is not UTF-8");

    EXPECT_OK("new: defaults from \"\"", hbond_points_new("", 1, 0.0, &out));
    EXPECT_OK("free", hbond_points_free(out));
    EXPECT_OK("new", hbond_points_new(YAML, N, 1e5, &p));
    require(hbond_points_state(p, committed, NULL, NULL) == HBOND_OK, "state");

    /* NULL handles */
    EXPECT("integrate: NULL handle", hbond_points_integrate(NULL, de, stress, NULL, NULL),
           HBOND_ERR_NULL_POINTER, "hbond_points_integrate", "`p` is NULL");
    EXPECT("update: NULL handle", hbond_points_update(NULL), HBOND_ERR_NULL_POINTER,
           "hbond_points_update", "`p` is NULL");
    EXPECT("revert: NULL handle", hbond_points_revert(NULL), HBOND_ERR_NULL_POINTER,
           "hbond_points_revert", "`p` is NULL");
    EXPECT("set_strength_factors: NULL handle", hbond_points_set_strength_factors(NULL, f),
           HBOND_ERR_NULL_POINTER, "hbond_points_set_strength_factors", "`p` is NULL");
    EXPECT("size: NULL handle", hbond_points_size(NULL, &n), HBOND_ERR_NULL_POINTER,
           "hbond_points_size", "`p` is NULL");
    EXPECT("state: NULL handle", hbond_points_state(NULL, stress, NULL, NULL),
           HBOND_ERR_NULL_POINTER, "hbond_points_state", "`p` is NULL");
    EXPECT("save: NULL handle", hbond_points_save(NULL, &buf, &len), HBOND_ERR_NULL_POINTER,
           "hbond_points_save", "`p` is NULL");
    require(buf == NULL && len == 0, "save's outputs are not NULL and 0 after an error");
    EXPECT("a foreign pointer as a handle",
           hbond_points_update((hbond_points *)&stack_object), HBOND_ERR_INVALID_HANDLE,
           "hbond_points_update", "`p` is not a live handle");

    /* Other NULL arguments */
    for (i = 0; i < 3 * N; i++) de[i] = i % 3 == 0 ? 1e-4 : -2e-5;
    EXPECT("integrate: NULL de", hbond_points_integrate(p, NULL, stress, NULL, NULL),
           HBOND_ERR_NULL_POINTER, "hbond_points_integrate", "`de` is NULL");
    EXPECT("integrate: NULL stress", hbond_points_integrate(p, de, NULL, NULL, NULL),
           HBOND_ERR_NULL_POINTER, "hbond_points_integrate", "`stress` is NULL");
    EXPECT("set_strength_factors: NULL f", hbond_points_set_strength_factors(p, NULL),
           HBOND_ERR_NULL_POINTER, "hbond_points_set_strength_factors", "`f` is NULL");
    EXPECT("size: NULL n", hbond_points_size(p, NULL), HBOND_ERR_NULL_POINTER,
           "hbond_points_size", "`n` is NULL");
    EXPECT("save: NULL buf", hbond_points_save(p, NULL, &len), HBOND_ERR_NULL_POINTER,
           "hbond_points_save", "`buf` is NULL");
    EXPECT("save: NULL len", hbond_points_save(p, &buf, NULL), HBOND_ERR_NULL_POINTER,
           "hbond_points_save", "`len` is NULL");
    EXPECT("version: NULL", hbond_version(NULL), HBOND_ERR_NULL_POINTER, "hbond_version",
           "`version` is NULL");
    EXPECT_OK("size", hbond_points_size(p, &n));
    require(n == N, "size");
    EXPECT_OK("version", hbond_version(&version));
    require(version && version[0] != '\0', "version");

    /* Non-finite and too large increments: errors that change nothing. */
    for (i = 0; i < 3 * N; i++) sentinel[i] = stress[i] = -12345.0;
    de[4] = NAN;
    EXPECT("integrate: NaN increment", hbond_points_integrate(p, de, stress, tangent, &fr),
           HBOND_ERR_INVALID_ARGUMENT, "hbond_points_integrate", "`de[4]` = NaN", "finite");
    require(fr.point == 1 && fr.kind == HBOND_FAILURE_NON_FINITE_INCREMENT,
            "the failure report of a NaN increment");
    require(memcmp(stress, sentinel, sizeof stress) == 0, "stress written after a failure");
    de[4] = -INFINITY;
    EXPECT("integrate: infinite increment", hbond_points_integrate(p, de, stress, NULL, &fr),
           HBOND_ERR_INVALID_ARGUMENT, "`de[4]` = -inf");
    de[4] = -2e-5;
    de[6] = 0.7;
    EXPECT("integrate: increment too large", hbond_points_integrate(p, de, stress, NULL, &fr),
           HBOND_ERR_POINT_FAILURE, "hbond_points_integrate", "`de` failed",
           "material point 2", "proposed step factor");
    require(fr.point == 2 && fr.kind == HBOND_FAILURE_INCREMENT_TOO_LARGE &&
                fr.step_factor > 0.0 && fr.step_factor < 1.0,
            "the failure report of a too large increment");
    require(memcmp(stress, sentinel, sizeof stress) == 0, "stress written after a failure");
    unchanged(p, committed, "failed integrations");
    EXPECT_OK("revert after a failed integration", hbond_points_revert(p));
    EXPECT("update after a failed integration", hbond_points_update(p), HBOND_ERR_NO_TRIAL,
           "hbond_points_update", "`p` has no trial state");
    unchanged(p, committed, "an update without a trial");
    de[6] = 1e-4;

    /* update and revert without a trial */
    EXPECT_OK("integrate", hbond_points_integrate(p, de, stress, tangent, &fr));
    require(fr.kind == HBOND_FAILURE_NONE && fr.step_factor == 1.0, "no failure reported");
    EXPECT_OK("revert", hbond_points_revert(p));
    EXPECT_OK("revert again (double revert: a no-op)", hbond_points_revert(p));
    unchanged(p, committed, "a double revert");
    EXPECT("update after a revert", hbond_points_update(p), HBOND_ERR_NO_TRIAL,
           "hbond_points_update", "`p` has no trial state");
    EXPECT_OK("integrate", hbond_points_integrate(p, de, stress, NULL, NULL));
    EXPECT_OK("update", hbond_points_update(p));
    EXPECT("update again (double update)", hbond_points_update(p), HBOND_ERR_NO_TRIAL,
           "hbond_points_update", "`p` has no trial state");
    require(hbond_points_state(p, committed, NULL, NULL) == HBOND_OK, "state");

    /* Strength factors */
    f[0] = 1.0; f[1] = 0.9; f[2] = NAN;
    EXPECT("set_strength_factors: NaN", hbond_points_set_strength_factors(p, f),
           HBOND_ERR_INVALID_ARGUMENT, "hbond_points_set_strength_factors", "`f[2]` = NaN",
           "finite and positive");
    f[2] = INFINITY;
    EXPECT("set_strength_factors: infinite", hbond_points_set_strength_factors(p, f),
           HBOND_ERR_INVALID_ARGUMENT, "`f[2]` = inf");
    f[0] = 0.0; f[2] = 1.0;
    EXPECT("set_strength_factors: zero", hbond_points_set_strength_factors(p, f),
           HBOND_ERR_INVALID_ARGUMENT, "`f[0]` = 0");
    f[0] = -1.0;
    EXPECT("set_strength_factors: negative", hbond_points_set_strength_factors(p, f),
           HBOND_ERR_INVALID_ARGUMENT, "`f[0]` = -1");
    f[0] = 1.0;
    EXPECT_OK("set_strength_factors", hbond_points_set_strength_factors(p, f));
    unchanged(p, committed, "new strength factors");

    /* Save buffers: truncated, garbled, freed twice, foreign */
    EXPECT_OK("save", hbond_points_save(p, &buf, &len));
    require(buf != NULL && len > 100, "a save buffer");
    EXPECT("load: NULL buf", hbond_points_load(NULL, len, &out), HBOND_ERR_NULL_POINTER,
           "hbond_points_load", "`buf` is NULL");
    EXPECT("load: NULL out", hbond_points_load(buf, len, NULL), HBOND_ERR_NULL_POINTER,
           "hbond_points_load", "`out` is NULL");
    EXPECT("load: truncated by one byte", hbond_points_load(buf, len - 1, &out),
           HBOND_ERR_CORRUPT_BUFFER, "hbond_points_load", "`buf`", "truncated");
    require(out == NULL, "*out is not NULL after a corrupt buffer");
    EXPECT("load: truncated to its header", hbond_points_load(buf, 20, &out),
           HBOND_ERR_CORRUPT_BUFFER, "`buf`", "truncated");
    EXPECT("load: empty", hbond_points_load(buf, 0, &out), HBOND_ERR_CORRUPT_BUFFER, "`buf`");
    flipped = malloc(len);
    require(flipped != NULL, "malloc");
    memcpy(flipped, buf, len);
    flipped[len / 2] ^= 0x10;
    EXPECT("load: a flipped bit", hbond_points_load(flipped, len, &out),
           HBOND_ERR_CORRUPT_BUFFER, "`buf`", "checksum");
    memcpy(flipped, "NOTHBOND", 8);
    EXPECT("load: not a snapshot", hbond_points_load(flipped, len, &out),
           HBOND_ERR_CORRUPT_BUFFER, "`buf`", "not an hbond snapshot");
    EXPECT("buffer_free: a buffer not from save", hbond_buffer_free(flipped),
           HBOND_ERR_INVALID_ARGUMENT, "hbond_buffer_free", "`buf` is not a live buffer");
    free(flipped);
    EXPECT_OK("load", hbond_points_load(buf, len, &out));
    EXPECT_OK("free the loaded handle", hbond_points_free(out));
    EXPECT_OK("buffer_free", hbond_buffer_free(buf));
    EXPECT("buffer_free again (double free)", hbond_buffer_free(buf),
           HBOND_ERR_INVALID_ARGUMENT, "hbond_buffer_free", "`buf` is not a live buffer");
    EXPECT_OK("buffer_free: NULL (a no-op)", hbond_buffer_free(NULL));

    /* A failure clears nothing; a success clears the message. */
    EXPECT("update without a trial", hbond_points_update(p), HBOND_ERR_NO_TRIAL, "`p`");
    EXPECT_OK("a success clears the message", hbond_points_size(p, &n));

    /* Freed handles */
    EXPECT_OK("free", hbond_points_free(p));
    EXPECT("integrate on a freed handle", hbond_points_integrate(p, de, stress, NULL, NULL),
           HBOND_ERR_INVALID_HANDLE, "hbond_points_integrate", "`p` is not a live handle");
    EXPECT("free again (double free)", hbond_points_free(p), HBOND_ERR_INVALID_HANDLE,
           "hbond_points_free", "`p` is not a live handle");
    EXPECT_OK("free: NULL (a no-op)", hbond_points_free(NULL));

    printf("misuse: %d cases hold\n", cases);
    return 0;
}
