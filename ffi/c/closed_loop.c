/* C test of the ddfl ABI: struct layouts against Rust's, error codes, and
 * closed loops on small discrete plants. Exit code 0 and "ok" when all pass.
 * Built and run by tests/c_abi.rs of the main workspace. */
#include "ddfl.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static int failures = 0;
#define CHECK(cond, ...)                                                       \
    do {                                                                       \
        if (!(cond)) {                                                         \
            failures++;                                                        \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                        \
            printf(__VA_ARGS__);                                               \
            printf("\n");                                                      \
        }                                                                      \
    } while (0)

static void layout(void) {
    CHECK(ddfl_abi_version() == DDFL_ABI_VERSION, "ABI version: library %u, header %u",
          (unsigned)ddfl_abi_version(), (unsigned)DDFL_ABI_VERSION);
    const size_t c[24] = {
        sizeof(ddfl_config_f32), offsetof(ddfl_config_f32, seed), offsetof(ddfl_config_f32, max_excitation_samples),
        offsetof(ddfl_config_f32, l), offsetof(ddfl_config_f32, rank_tolerance), offsetof(ddfl_config_f32, beta_max),
        offsetof(ddfl_config_f32, dither_hold),
        sizeof(ddfl_config_f64), offsetof(ddfl_config_f64, seed), offsetof(ddfl_config_f64, max_excitation_samples),
        offsetof(ddfl_config_f64, l), offsetof(ddfl_config_f64, rank_tolerance), offsetof(ddfl_config_f64, beta_max),
        offsetof(ddfl_config_f64, dither_hold),
        sizeof(ddfl_status_f32), offsetof(ddfl_status_f32, beta_hat), offsetof(ddfl_status_f32, anomaly_latched),
        offsetof(ddfl_status_f32, beta_from_prior), offsetof(ddfl_status_f32, noise_level),
        sizeof(ddfl_status_f64), offsetof(ddfl_status_f64, beta_hat), offsetof(ddfl_status_f64, anomaly_latched),
        offsetof(ddfl_status_f64, beta_from_prior), offsetof(ddfl_status_f64, noise_level),
    };
    for (uint32_t i = 0; i < 24; i++)
        CHECK(c[i] == ddfl_abi_layout(i), "layout entry %u: C %zu, Rust %zu", i, c[i], ddfl_abi_layout(i));
    CHECK(ddfl_f32_r1_size() <= sizeof(ddfl_f32_r1), "f32_r1 storage");
    CHECK(ddfl_f32_r2_size() <= sizeof(ddfl_f32_r2), "f32_r2 storage");
    CHECK(ddfl_f32_r3_size() <= sizeof(ddfl_f32_r3), "f32_r3 storage");
    CHECK(ddfl_f64_r1_size() <= sizeof(ddfl_f64_r1), "f64_r1 storage");
    CHECK(ddfl_f64_r2_size() <= sizeof(ddfl_f64_r2), "f64_r2 storage");
    CHECK(ddfl_f64_r3_size() <= sizeof(ddfl_f64_r3), "f64_r3 storage");
    CHECK(ddfl_f32_r3_m12_size() <= sizeof(ddfl_f32_r3_m12), "f32_r3_m12 storage");
    CHECK(ddfl_f64_r3_m12_size() <= sizeof(ddfl_f64_r3_m12), "f64_r3_m12 storage");
}

/* x1' = x2, x2' = -sin(x1) + 0.5 + 2 u, integrated by 50 Euler substeps. */
static void plant2(double x[2], double u, double t) {
    double h = t / 50.0;
    for (int i = 0; i < 50; i++) {
        double a = -sin(x[0]) + 0.5 + 2.0 * u;
        x[0] += h * x[1];
        x[1] += h * a;
    }
}

static void errors(void) {
    ddfl_config_f32 cfg;
    ddfl_f32_r2 c;
    float u;
    CHECK(ddfl_f32_config_default(&cfg, 0.01f) == DDFL_OK, "default");
    CHECK(ddfl_f32_r2_init(NULL, &cfg) == DDFL_E_NULL, "null storage");
    CHECK(ddfl_f32_r2_init(&c, NULL) == DDFL_E_NULL, "null config");
    memset(&c, 0, sizeof c);
    CHECK(ddfl_f32_r2_step(&c, 0.0f, &u) == DDFL_E_UNINIT, "uninitialized storage");
    static _Alignas(8) unsigned char buf[sizeof(ddfl_f32_r2) + 8];
    CHECK(ddfl_f32_r2_init((ddfl_f32_r2 *)(buf + 1), &cfg) == DDFL_E_ALIGN, "misaligned storage");
    ddfl_config_f32 bad = cfg;
    bad.sample_period = 0.0f;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_SAMPLE_PERIOD, "T = 0");
    bad = cfg;
    bad.u_min = 1.0f;
    bad.u_max = 1.0f;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_ACTUATOR_LIMITS, "u_min = u_max");
    bad = cfg;
    bad.safe_mode = 7;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_FIELD, "safe_mode = 7");
    bad = cfg;
    bad.gains[1] = NAN;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_GAINS, "NaN gain");
    bad = cfg;
    bad.beta_min = 0.0f;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_BETA_MIN, "beta_min = 0");
    bad = cfg;
    bad.u_min = -2.0f;
    bad.u_max = 2.0f; /* the default excitation spans +-4 */
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_EXCITATION, "excitation outside limits");
    bad = cfg;
    bad.l = 5; /* below 2 rho + 2 = 6 */
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_COLUMNS, "l = 5");
    bad = cfg;
    bad.l = 70000;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_FIELD, "l = 70000");
    bad = cfg;
    bad.mode = 1; /* robust without beta_sign and beta_max */
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_PRIOR, "robust without a prior");
    bad.beta_sign = 1;
    bad.beta_max = 20.0f;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_OK, "robust with a prior");
    bad.dither_hold = 0;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_ROBUST, "robust with dither_hold = 0");
    bad.dither_hold = 5;
    bad.forgetting_time = 0.0f;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_E_ROBUST, "robust with forgetting_time = 0");
    /* Robust mode in closed loop on the same plant: the status reports the
     * law's beta and the estimated noise level once running. */
    bad.forgetting_time = cfg.forgetting_time;
    bad.sample_period = 0.02f;
    bad.gains[0] = -20.0f;
    bad.gains[1] = -10.0f;
    bad.beta_min = 0.2f;
    CHECK(ddfl_f32_r2_init(&c, &bad) == DDFL_OK, "robust init");
    float ur = 0.0f;
    double x[2] = {0.5, 0.0};
    for (int k = 0; k < 1500; k++) {
        ddfl_f32_r2_step(&c, (float)x[0], &ur);
        plant2(x, ur, 0.02);
    }
    ddfl_status_f32 st;
    CHECK(ddfl_f32_r2_status(&c, &st) == DDFL_OK, "robust status");
    CHECK(st.phase == DDFL_PHASE_RUNNING, "robust running: phase %d", st.phase);
    CHECK(st.beta_law > 1.9f && st.beta_law < 2.3f, "robust beta_law %g", st.beta_law);
    CHECK(st.noise_level == st.noise_level, "robust noise level %g", st.noise_level);
    CHECK(fabs(x[0]) < 0.05, "robust regulates y: %g", x[0]);
}

static float run_f32_r2(ddfl_f32_r2 *c, float *us, int n, float ref) {
    double x[2] = {0.5, 0.0};
    for (int k = 0; k < n; k++) {
        float u;
        int32_t e = (k == 250) ? ddfl_f32_r2_step(c, NAN, &u) : ddfl_f32_r2_step(c, (float)x[0], &u);
        CHECK(e == DDFL_OK, "step %d: %d", k, e);
        CHECK(isfinite(u) && fabsf(u) <= 20.0f, "u(%d) = %g", k, u);
        if (k == 250) {
            ddfl_status_f32 s;
            ddfl_f32_r2_status(c, &s);
            CHECK(s.fault == 1 && s.rejected == 1, "NaN rejected: fault %d rejected %u", s.fault, s.rejected);
        }
        if (k == 400) {
            const float fast[2] = {-40.0f, -14.0f};
            CHECK(ddfl_f32_r2_set_gains(c, fast) == DDFL_OK, "set_gains");
            const float r[3] = {ref, 0.0f, 0.0f};
            CHECK(ddfl_f32_r2_set_reference(c, r) == DDFL_OK, "set_reference");
        }
        us[k] = u;
        plant2(x, u, 0.02);
    }
    return (float)x[0];
}

static void closed_loop_f32_r2(void) {
    /* The paper's T = 0.02 s: in f32 the certificate refuses shorter
     * periods for some excitation seeds (see the README's f32/f64 table). */
    ddfl_config_f32 cfg;
    ddfl_f32_config_default(&cfg, 0.02f);
    cfg.gains[0] = -20.0f;
    cfg.gains[1] = -10.0f;
    cfg.l = 8; /* the paper's window */
    cfg.u_min = -20.0f;
    cfg.u_max = 20.0f;
    static ddfl_f32_r2 c;
    CHECK(ddfl_f32_r2_init(&c, &cfg) == DDFL_OK, "init");
    static float a[800], b[800];
    float y = run_f32_r2(&c, a, 800, 0.1f);
    ddfl_status_f32 s;
    ddfl_f32_r2_status(&c, &s);
    CHECK(s.phase == DDFL_PHASE_RUNNING, "phase %d (refusal %d)", s.phase, s.refusal);
    CHECK(fabsf(s.beta_hat - 2.0f) < 0.05f, "beta_hat %g", s.beta_hat);
    CHECK(fabsf(y - 0.1f) < 0.01f, "y(16 s) = %g, reference 0.1", y);
    printf("f32_r2: beta_hat %.5f, y(16 s) %.5f (ref 0.1), rejected %u\n", s.beta_hat, y, s.rejected);
    /* reset() keeps the law in force: restore the initial one, reset, and
     * the same inputs give bit-identical outputs. */
    const float k0[2] = {-20.0f, -10.0f};
    const float r0[3] = {0.0f, 0.0f, 0.0f};
    CHECK(ddfl_f32_r2_set_gains(&c, k0) == DDFL_OK && ddfl_f32_r2_set_reference(&c, r0) == DDFL_OK, "restore");
    CHECK(ddfl_f32_r2_reset(&c) == DDFL_OK, "reset");
    run_f32_r2(&c, b, 800, 0.1f);
    CHECK(memcmp(a, b, sizeof a) == 0, "reset is not bit-identical");
}

static void closed_loop_f64_r1(void) {
    /* x' = sin(x) + 0.3 + 1.5 u (open-loop unstable), T = 0.01. */
    ddfl_config_f64 cfg;
    ddfl_f64_config_default(&cfg, 0.01);
    cfg.gains[0] = -5.0;
    cfg.beta_sign = 1;
    static ddfl_f64_r1 c;
    CHECK(ddfl_f64_r1_init(&c, &cfg) == DDFL_OK, "init f64_r1");
    double x = 0.8;
    for (int k = 0; k < 600; k++) {
        double u;
        CHECK(ddfl_f64_r1_step(&c, x, &u) == DDFL_OK && isfinite(u), "step");
        for (int i = 0; i < 50; i++) x += 0.01 / 50 * (sin(x) + 0.3 + 1.5 * u);
    }
    ddfl_status_f64 s;
    ddfl_f64_r1_status(&c, &s);
    CHECK(s.phase == DDFL_PHASE_RUNNING && fabs(x) < 1e-3, "f64_r1: phase %d x %g", s.phase, x);
    CHECK(fabs(s.beta_hat - 1.5) < 0.05, "f64_r1 beta_hat %g", s.beta_hat);
    printf("f64_r1: beta_hat %.5f, x(6 s) %.2e\n", s.beta_hat, x);
}

/* x1' = x2, x2' = x3, x3' = -x1 + 0.5 x3 + 1.5 u (open-loop unstable: the
 * linear part of the family's r3_vdp), 50 Euler substeps per sample. */
static void plant3(double x[3], double u, double t) {
    double h = t / 50.0;
    for (int i = 0; i < 50; i++) {
        double a = -x[0] + 0.5 * x[2] + 1.5 * u;
        x[0] += h * x[1];
        x[1] += h * x[2];
        x[2] += h * a;
    }
}

/* FNV-1a over the bits of every u: tests/c_abi.rs runs the same loop on
 * ddfl-core's Controller<f32, 3, 4, 12> and compares. */
static uint64_t fnv(uint64_t h, float u) {
    uint32_t b;
    memcpy(&b, &u, sizeof b);
    for (int i = 0; i < 4; i++) {
        h ^= (b >> (8 * i)) & 0xff;
        h *= 0x100000001b3ull;
    }
    return h;
}

static void closed_loop_f32_r3_m12(void) {
    /* Robust mode on rho = 3 with the m = 12 hand-over window (robust
     * mode's default for rho = 3), T = 0.01, poles -2, -3, -4, the prior
     * [0.15, 15] around beta = 1.5, 40 s noise-free. */
    ddfl_config_f32 cfg;
    ddfl_f32_config_default(&cfg, 0.01f);
    cfg.gains[0] = -24.0f;
    cfg.gains[1] = -26.0f;
    cfg.gains[2] = -9.0f;
    cfg.mode = 1;
    cfg.beta_sign = 1;
    cfg.beta_min = 0.15f;
    cfg.beta_max = 15.0f;
    static ddfl_f32_r3_m12 c;
    CHECK(ddfl_f32_r3_m12_init(&c, &cfg) == DDFL_OK, "init f32_r3_m12");
    double x[3] = {0.5, 0.0, 0.0};
    uint64_t h = 0xcbf29ce484222325ull;
    for (int k = 0; k < 4000; k++) {
        float u;
        CHECK(ddfl_f32_r3_m12_step(&c, (float)x[0], &u) == DDFL_OK && isfinite(u), "step %d", k);
        h = fnv(h, u);
        plant3(x, u, 0.01);
    }
    ddfl_status_f32 s;
    ddfl_f32_r3_m12_status(&c, &s);
    CHECK(s.phase == DDFL_PHASE_RUNNING, "f32_r3_m12: phase %d", s.phase);
    /* Noise-free, the closed-loop estimate is exact to the discretization
     * and f32 rounding: 1 % of beta (the family's r3_vdp at sigma = 0 ends
     * within 0.1 %). */
    CHECK(fabsf(s.beta_law - 1.5f) < 0.015f, "f32_r3_m12 beta_law %g", s.beta_law);
    CHECK(fabs(x[0]) < 1e-3, "f32_r3_m12 regulates y: %g", x[0]);
    printf("f32_r3_m12: beta_law %.5f, y(40 s) %.2e, u hash %016llx\n", s.beta_law, x[0],
           (unsigned long long)h);
}

int main(void) {
    layout();
    errors();
    closed_loop_f32_r2();
    closed_loop_f64_r1();
    closed_loop_f32_r3_m12();
    if (failures == 0) printf("ok\n");
    return failures == 0 ? 0 : 1;
}
