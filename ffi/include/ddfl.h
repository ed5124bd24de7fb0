/*
 * ddfl.h — C ABI of ddfl-core: data-driven feedback linearization.
 *
 * Link with libddfl_ffi.a (built from ffi/: `cargo build --release`, or with
 * `--target thumbv7em-none-eabihf` for a Cortex-M4F/M7). No allocation: the
 * caller owns each controller's storage (a static or a stack object of the
 * ddfl_<scalar>_r<rho> type below). Every function returns DDFL_OK (0) or a
 * negative error code; the per-sample calls are bounded in time and never
 * fail once the storage is initialized.
 *
 * Variants: f32/f64 x rho = 1, 2, 3, with m = rho + 1, and rho = 3 with
 * m = 12 (ddfl_*_r3_m12: robust mode's hand-over window for rho = 3, the
 * one to use in robust mode on a third-order plant); the number of
 * identification columns l is a configuration field (0: the default
 * 2 (2 rho + 2); the paper uses l = 8 at rho = 2). The configuration is the
 * C view of ddfl-core's Settings, field by field, with the same defaults.
 * Kept in sync with src/abi.rs by compile-time asserts (storage sizes) and
 * by tests/c_abi.rs in the main workspace (struct layouts, through
 * ddfl_abi_layout).
 *
 * Linking: `gcc main.c libddfl_ffi.a -lm` (no further flags needed;
 * -Wl,--gc-sections drops the unused variants).
 */
#ifndef DDFL_H
#define DDFL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ABI this header describes: a struct's layout, a function's signature
 * or meaning, or an error code changes only with a new number. A program
 * checks it once against the library it links:
 * `ddfl_abi_version() == DDFL_ABI_VERSION` (the struct layouts can be
 * checked field by field with ddfl_abi_layout, below). */
#define DDFL_ABI_VERSION 2
uint32_t ddfl_abi_version(void);

/* Error codes. */
#define DDFL_OK 0
#define DDFL_E_NULL (-1)            /* a pointer argument was NULL */
#define DDFL_E_ALIGN (-2)           /* storage not 8-byte aligned */
#define DDFL_E_UNINIT (-3)          /* storage not initialized by ddfl_*_init */
#define DDFL_E_FIELD (-4)           /* safe_mode, excitation_kind, beta_sign or mode out of range; l or prbs_hold too large */
#define DDFL_E_SAMPLE_PERIOD (-10)  /* T not finite/positive or too small */
#define DDFL_E_GAINS (-11)          /* a gain is not finite */
#define DDFL_E_POLES (-12)
#define DDFL_E_REFERENCE (-13)      /* a reference value is not finite */
#define DDFL_E_ACTUATOR_LIMITS (-14) /* u_min >= u_max, NaN, bad rate or u_initial */
#define DDFL_E_OUTPUT_BOUNDS (-15)  /* y_min >= y_max or NaN */
#define DDFL_E_EXCITATION (-16)     /* excitation invalid or outside [u_min, u_max] */
#define DDFL_E_SAFE_OUTPUT (-17)    /* safe_u not finite or outside the limits */
#define DDFL_E_BETA_MIN (-18)       /* beta_min not finite or <= 0 */
#define DDFL_E_ACCEPTANCE (-19)     /* max_error_bound, timeout ... invalid */
#define DDFL_E_COLUMNS (-20)        /* l outside 2 rho + 2 ..= 60000 */
#define DDFL_E_MODEL (-21)          /* the estimator could not be formed */
#define DDFL_E_PRIOR (-22)          /* beta_max <= beta_min, or robust mode without beta_sign/beta_max */
#define DDFL_E_ROBUST (-23)         /* alpha_drift, forgetting_time, beta_accuracy, exploration_time, dither_* invalid */
#define DDFL_E_OTHER (-24)          /* a configuration error newer than this header */

/* Phases (ddfl_status_*.phase). */
#define DDFL_PHASE_EXCITING 0
#define DDFL_PHASE_RUNNING 1
#define DDFL_PHASE_RECOVERING 2
#define DDFL_PHASE_REFUSED 3
/* A phase, refusal or fault value newer than this header. */
#define DDFL_UNKNOWN 99

/* Configuration. Start from ddfl_*_config_default(), then set fields. */
#define DDFL_CONFIG_FIELDS(F)                                                  \
    F sample_period;      /* T in seconds */                                   \
    F gains[3];           /* K, first rho used: v = K (xi - xi_ref) + y_ref^(rho) */ \
    F reference[4];       /* y_ref, derivatives to rho-1, then y_ref^(rho) at [rho] */ \
    F u_min, u_max;       /* actuator limits (+-INFINITY: none) */             \
    F rate_limit;         /* |du/dt| limit in units/s; <= 0: none */           \
    F u_initial;          /* input before the first sample */                  \
    F y_min, y_max;       /* plausibility bounds on y (+-INFINITY: none) */    \
    F safe_u;             /* output when safe_mode == 1 */                     \
    int32_t safe_mode;    /* 0: hold last u, 1: apply safe_u */                \
    int32_t excitation_kind; /* 0: Gaussian, 1: PRBS */                        \
    F excitation_mean;                                                         \
    F excitation_amplitude; /* sigma (Gaussian) or amplitude (PRBS) */         \
    F excitation_bound;   /* Gaussian clip half-width */                       \
    uint32_t prbs_hold;   /* samples per PRBS bit */                           \
    uint64_t seed;        /* excitation seed */                                \
    F beta_min;           /* refuse |beta_hat| < beta_min */                   \
    int32_t beta_sign;    /* -1, 0 (unknown), +1 */                            \
    F max_error_bound;    /* refuse when the certificate's bound exceeds it */ \
    uint32_t max_excitation_samples; /* excitation timeout, >= l + rho + 2 */  \
    uint32_t l;           /* identification columns; 0: 2 (2 rho + 2) */      \
    F y_resolution;       /* resolution of y for the certificate; 0: none */   \
    F rank_tolerance;     /* certificate rank tolerance; <= 0: default */    \
    int32_t mode;         /* 0: the paper's method, 1: robust */              \
    F beta_max;           /* prior upper bound on |beta|; <= 0: none */      \
    F alpha_drift;        /* robust: intensity of alpha's random walk; NaN: derived */ \
    F forgetting_time;    /* robust: memory of the beta estimator, s; NaN: derived */ \
    F beta_accuracy;      /* robust: relative SE of beta_hat the dither aims at */ \
    F exploration_time;   /* robust: seconds of full dither; NaN: derived */ \
    F dither_amplitude;   /* robust: dither amplitude; 0: off; NaN: excitation level */ \
    uint32_t dither_hold; /* robust: samples per dither bit */

typedef struct ddfl_config_f32 { DDFL_CONFIG_FIELDS(float) } ddfl_config_f32;
typedef struct ddfl_config_f64 { DDFL_CONFIG_FIELDS(double) } ddfl_config_f64;

/* Status of the latest sample. */
#define DDFL_STATUS_FIELDS(F)                                                  \
    F u;                  /* applied input */                                  \
    int32_t phase;        /* DDFL_PHASE_* */                                   \
    int32_t refusal;      /* 0 none, 1 rank, 2 ill-conditioned, 3 not finite,  \
                             4 |beta| too small, 5 sign, 6 timeout,            \
                             7 sign uncertain, 8 above beta_max */             \
    int32_t fault;        /* 0 none, 1 non-finite, 2 implausible, 3 missed, 4 anomaly */ \
    int32_t has_estimate; /* 1: xi_hat, alpha_hat valid */                     \
    F xi_hat[3];                                                               \
    F alpha_hat;                                                               \
    F beta_hat;           /* NaN until identified */                           \
    uint32_t rejected, missed, anomalies, saturated;                           \
    int32_t anomaly_latched;                                                   \
    int32_t beta_from_prior; /* robust: window refused, started inside the prior */ \
    F beta_law;           /* the beta the law divides by; NaN until running */ \
    F noise_level;        /* robust: estimated noise sigma of y; NaN otherwise */

typedef struct ddfl_status_f32 { DDFL_STATUS_FIELDS(float) } ddfl_status_f32;
typedef struct ddfl_status_f64 { DDFL_STATUS_FIELDS(double) } ddfl_status_f64;

int32_t ddfl_f32_config_default(ddfl_config_f32 *cfg, float sample_period);
int32_t ddfl_f64_config_default(ddfl_config_f64 *cfg, double sample_period);

/* Controller storage and functions, one set per variant.
 * step and step_missed are bounded (no data-dependent loop, no allocation,
 * no panic) and safe to call from an interrupt. Worst-case stack on a
 * Cortex-M4F (thumbv7em-none-eabihf, release): 224 / 264 / 304 / 304 bytes
 * for the f32 rho = 1 / 2 / 3 / 3 with m = 12 variants
 * (`bash scripts/footprint.sh`, rho = 1 and 2 checked in CI against 264).
 * The f64 variants use software double precision there. */
#define DDFL_VARIANT(NAME, F, CFG, STATUS, SIZE)                               \
    typedef struct NAME { _Alignas(8) unsigned char opaque[SIZE]; } NAME;      \
    size_t NAME##_size(void); /* bytes used, <= sizeof(NAME) */                \
    int32_t NAME##_init(NAME *c, const CFG *cfg);                              \
    int32_t NAME##_step(NAME *c, F y, F *u);          /* one sample */         \
    int32_t NAME##_step_missed(NAME *c, F *u);        /* a missed sample */    \
    int32_t NAME##_status(NAME *c, STATUS *out);                               \
    int32_t NAME##_reset(NAME *c);                                             \
    int32_t NAME##_set_gains(NAME *c, const F *gains);     /* rho values */    \
    int32_t NAME##_set_reference(NAME *c, const F *ref);   /* rho + 1 values */ \
    int32_t NAME##_restart_excitation(NAME *c);

#define DDFL_F32_R1_SIZE 640
#define DDFL_F32_R2_SIZE 808
#define DDFL_F32_R3_SIZE 1072
#define DDFL_F64_R1_SIZE 1200
#define DDFL_F64_R2_SIZE 1552
#define DDFL_F64_R3_SIZE 2080
#define DDFL_F32_R3_M12_SIZE 1288
#define DDFL_F64_R3_M12_SIZE 2504

DDFL_VARIANT(ddfl_f32_r1, float, ddfl_config_f32, ddfl_status_f32, DDFL_F32_R1_SIZE)
DDFL_VARIANT(ddfl_f32_r2, float, ddfl_config_f32, ddfl_status_f32, DDFL_F32_R2_SIZE)
DDFL_VARIANT(ddfl_f32_r3, float, ddfl_config_f32, ddfl_status_f32, DDFL_F32_R3_SIZE)
DDFL_VARIANT(ddfl_f64_r1, double, ddfl_config_f64, ddfl_status_f64, DDFL_F64_R1_SIZE)
DDFL_VARIANT(ddfl_f64_r2, double, ddfl_config_f64, ddfl_status_f64, DDFL_F64_R2_SIZE)
DDFL_VARIANT(ddfl_f64_r3, double, ddfl_config_f64, ddfl_status_f64, DDFL_F64_R3_SIZE)
DDFL_VARIANT(ddfl_f32_r3_m12, float, ddfl_config_f32, ddfl_status_f32, DDFL_F32_R3_M12_SIZE)
DDFL_VARIANT(ddfl_f64_r3_m12, double, ddfl_config_f64, ddfl_status_f64, DDFL_F64_R3_M12_SIZE)

/* Layout self-check: sizes and offsets of the structs above as Rust lays
 * them out (index order: config_f32 size, .seed, .max_excitation_samples,
 * .l, .rank_tolerance, .beta_max, .dither_hold; config_f64 ...; status_f32
 * size, .beta_hat, .anomaly_latched, .beta_from_prior, .noise_level;
 * status_f64 ...). */
size_t ddfl_abi_layout(uint32_t index);

#ifdef __cplusplus
}
#endif

#endif /* DDFL_H */
