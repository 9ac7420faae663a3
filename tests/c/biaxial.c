/*
 * A bonded biaxial test of four material points through the C interface,
 * compared bit for bit with hbond_core::Points on the same path.
 *
 *   biaxial REFERENCE
 *
 * The path, as a finite-element code would drive it:
 *   1. four points of a bonded material (60 directions), consolidated to
 *      100 kPa, with the strength factors 1, 0.9, 1.1 and 0.8;
 *   2. STEPS steps of axial strain D at constant lateral stress P: at each
 *      step, a Newton iteration on every point's lateral strain increment
 *      with the consistent tangent (integrate again and again from the
 *      committed state, then update). Points 2 and 3 are sheared as well
 *      (a fixed eps12 increment); bonds break on the way;
 *   3. after step STEPS/2, the state is saved, loaded into a second handle,
 *      and both handles go on: they must agree bit for bit;
 *   4. a last increment too large for the small-strain kinematics: the
 *      point failure is handled as an FE code does, by reverting and
 *      cutting the step by the proposed factor, then finishing the rest.
 *
 * REFERENCE is written by crates/hbond-capi/tests/c_programs.rs, which runs
 * the same path on hbond_core::Points: raw little-endian doubles, for each
 * step the committed stresses (n*3) and the last tangents (n*9), then the
 * number of failed attempts of the last increment, the final stresses
 * (n*3), strains (n*3) and bond failure ratios (n). The constants below
 * must equal those of that file.
 *
 * The reference is computed with numerics.threads: 1.
 *
 * Exit status 0 when every value matches; 1 with a message otherwise.
 */
#include "hbond.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N 4
#define STEPS 100
#define D 1.0e-4      /* axial strain increment per step */
#define P 1.0e5       /* consolidation and lateral stress [Pa] */
#define TOL 1.0e-9    /* relative tolerance on the lateral stress */
#define MAX_IT 25     /* Newton iterations per step */

/* numerics.threads: 1 by default; -DTHREADS=0 spreads the points over a
 * pool of every core, which must not change a bit. */
#ifndef THREADS
#define THREADS 1
#endif
#define STRINGIFY_(x) #x
#define STRINGIFY(x) STRINGIFY_(x)
static const char *YAML =
    "fabric: {directions: 60}\n"
    "numerics: {threads: " STRINGIFY(THREADS) "}\n";
static const double FACTORS[N] = {1.0, 0.9, 1.1, 0.8};
static const double SHEAR[N] = {0.0, 0.0, 0.2, -0.1}; /* de12 / D */
static const double JUMP[3] = {0.6, -0.15, 0.05};

/* The reference values, read from the file, and where we are in them. */
static double *ref;
static size_t ref_len, ref_at;

static void fail(const char *what) {
    fprintf(stderr, "biaxial: %s\n", what);
    exit(1);
}

static void check_status(int status, const char *call) {
    if (status != HBOND_OK) {
        fprintf(stderr, "biaxial: %s returned %d: %s\n", call, status, hbond_last_error());
        exit(1);
    }
}

/* Compare `len` values with the next reference values, bit for bit. */
static void compare(const char *what, int step, const double *v, size_t len) {
    size_t k;
    if (ref_at + len > ref_len) fail("the reference file is too short");
    for (k = 0; k < len; k++) {
        if (memcmp(&v[k], &ref[ref_at + k], sizeof(double)) != 0) {
            fprintf(stderr, "biaxial: %s at step %d, value %zu: C %.17g, Rust %.17g\n", what,
                    step, k, v[k], ref[ref_at + k]);
            exit(1);
        }
    }
    ref_at += len;
}

/* Two handles must agree bit for bit. */
static void same(const char *what, const double *a, const double *b, size_t len) {
    if (memcmp(a, b, len * sizeof(double)) != 0) {
        fprintf(stderr, "biaxial: %s differs between the saved-and-loaded handle and the original\n",
                what);
        exit(1);
    }
}

/*
 * One step at constant lateral stress: Newton on each point's de22, from
 * the guess `de22` (updated in place), then commit.
 */
static void step(hbond_points *h, double *de22, double *stress, double *tangent) {
    double de[3 * N];
    hbond_failure f;
    int i, it;
    for (i = 0; i < N; i++) {
        de[3 * i] = D;
        de[3 * i + 1] = de22[i];
        de[3 * i + 2] = SHEAR[i] * D;
    }
    for (it = 0; it < MAX_IT; it++) {
        int done = 1;
        check_status(hbond_points_integrate(h, de, stress, tangent, &f), "hbond_points_integrate");
        if (f.kind != HBOND_FAILURE_NONE || f.step_factor != 1.0) fail("a failure report on success");
        for (i = 0; i < N; i++) {
            double r = stress[3 * i + 1] - P;
            if (fabs(r) > TOL * P) {
                done = 0;
                de[3 * i + 1] -= r / tangent[9 * i + 4];
            }
        }
        if (done) break;
    }
    for (i = 0; i < N; i++) de22[i] = de[3 * i + 1];
    check_status(hbond_points_update(h), "hbond_points_update");
}

/*
 * The increment `JUMP` for every point, cut as an FE code cuts its time
 * step: on a point failure, revert and retry with the proposed factor;
 * after a success, commit and do the rest. Returns the failed attempts.
 */
static int jump(hbond_points *h) {
    double rest = 1.0, scale = 1.0, de[3 * N], stress[3 * N];
    int failures = 0;
    while (rest > 1e-12) {
        double part = scale < rest ? scale : rest;
        hbond_failure f;
        int i, k, status;
        for (i = 0; i < N; i++)
            for (k = 0; k < 3; k++) de[3 * i + k] = part * JUMP[k];
        status = hbond_points_integrate(h, de, stress, NULL, &f);
        if (status == HBOND_ERR_POINT_FAILURE) {
            if (!(f.step_factor > 0.0 && f.step_factor < 1.0)) fail("a step factor outside (0, 1)");
            if (f.kind != HBOND_FAILURE_INCREMENT_TOO_LARGE) fail("not an increment too large");
            if (f.point >= N) fail("a failed point index out of range");
            if (!strstr(hbond_last_error(), "hbond_points_integrate: `de`"))
                fail("the failure's message does not name `de`");
            check_status(hbond_points_revert(h), "hbond_points_revert");
            scale = part * f.step_factor;
            failures++;
            if (failures > 20) fail("the step was cut 20 times");
            continue;
        }
        check_status(status, "hbond_points_integrate (jump)");
        check_status(hbond_points_update(h), "hbond_points_update (jump)");
        rest -= part;
    }
    return failures;
}

static void read_reference(const char *path) {
    FILE *fp = fopen(path, "rb");
    long size;
    if (!fp) fail("cannot open the reference file");
    if (fseek(fp, 0, SEEK_END) != 0 || (size = ftell(fp)) < 0 || fseek(fp, 0, SEEK_SET) != 0)
        fail("cannot size the reference file");
    ref_len = (size_t)size / sizeof(double);
    ref = malloc(ref_len * sizeof(double) + 1);
    if (!ref || fread(ref, sizeof(double), ref_len, fp) != ref_len) fail("cannot read the reference file");
    fclose(fp);
}

int main(int argc, char **argv) {
    hbond_points *p = NULL, *q = NULL;
    double de22_p[N], de22_q[N], s_p[3 * N], t_p[9 * N], s_q[3 * N], t_q[9 * N];
    double strain[3 * N], ratio[N];
    const char *version = NULL;
    size_t n = 0;
    int i, k, failures;

    if (argc != 2) fail("usage: biaxial REFERENCE");
    read_reference(argv[1]);

    check_status(hbond_version(&version), "hbond_version");
    check_status(hbond_points_new(YAML, N, P, &p), "hbond_points_new");
    check_status(hbond_points_size(p, &n), "hbond_points_size");
    if (n != N) fail("hbond_points_size is not N");
    check_status(hbond_points_set_strength_factors(p, FACTORS), "hbond_points_set_strength_factors");
    for (i = 0; i < N; i++) de22_p[i] = -0.3 * D;

    for (k = 1; k <= STEPS; k++) {
        step(p, de22_p, s_p, t_p);
        if (q) {
            step(q, de22_q, s_q, t_q);
            same("a trial stress", s_p, s_q, 3 * N);
            same("a tangent", t_p, t_q, 9 * N);
        }
        check_status(hbond_points_state(p, s_p, NULL, NULL), "hbond_points_state");
        compare("the committed stress", k, s_p, 3 * N);
        compare("the tangent", k, t_p, 9 * N);
        if (k == STEPS / 2) {
            uint8_t *buf = NULL;
            size_t len = 0;
            check_status(hbond_points_save(p, &buf, &len), "hbond_points_save");
            check_status(hbond_points_load(buf, len, &q), "hbond_points_load");
            check_status(hbond_buffer_free(buf), "hbond_buffer_free");
            memcpy(de22_q, de22_p, sizeof de22_p);
        }
    }
    check_status(hbond_points_state(p, NULL, NULL, ratio), "hbond_points_state");
    for (i = 0; i < N; i++)
        if (!(ratio[i] > 0.0)) fail("no bond broke on the biaxial path");

    failures = jump(p);
    if (failures < 1) fail("the last increment did not fail");
    if (jump(q) != failures) fail("the loaded handle cut the last increment differently");
    {
        double f = (double)failures;
        compare("the failed attempts of the last increment", STEPS + 1, &f, 1);
    }
    check_status(hbond_points_state(p, s_p, strain, ratio), "hbond_points_state");
    compare("the final stress", STEPS + 1, s_p, 3 * N);
    compare("the final strain", STEPS + 1, strain, 3 * N);
    compare("the final bond failure ratio", STEPS + 1, ratio, N);
    {
        double s2[3 * N], e2[3 * N], r2[N];
        check_status(hbond_points_state(q, s2, e2, r2), "hbond_points_state");
        same("the final stress", s_p, s2, 3 * N);
        same("the final strain", strain, e2, 3 * N);
        same("the final bond failure ratio", ratio, r2, N);
    }
    if (ref_at != ref_len) fail("the reference file has more values than the path");

    check_status(hbond_points_free(p), "hbond_points_free");
    check_status(hbond_points_free(q), "hbond_points_free");
    free(ref);
    printf("biaxial: hbond %s, %d steps of %d points, %d failed attempt(s) of the last increment, "
           "%zu values equal bit for bit; final sigma11 of point 0 = %.17g Pa\n",
           version, STEPS, N, failures, ref_len, s_p[0]);
    return 0;
}
