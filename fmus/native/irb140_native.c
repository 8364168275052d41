/*
 * The native IRB140 units: the FMI 2.0 co-simulation layer over the numeric core (src/irb140/core),
 * with no Python at run time.
 *
 * One library serves the five units; each FMU carries it as binaries/<platform>/<modelIdentifier>
 * and says in resources/irb140_native.txt which unit it is and what its variables are: their
 * value references, types, causalities, names and start values, written at build from the Python
 * unit of the same name (fmus/build.py), so that the model descriptions of the two flavours are
 * the same and a system can swap one for the other. The numbers travel as the hexadecimal of
 * their IEEE bits (no locale can misread them). The trajectory unit plays the plan packed at
 * export (resources/plan.bin, little-endian doubles) of the scenario in resources/scenario.toml.
 *
 * The FMI contract is the Python units' (fmus/irb140_unit_support.py, ContractUnit): the life
 * cycle (instantiated, initialization, step, error, terminated), values set only where the
 * standard allows (inputs and, before initialisation ends, parameters; finite Reals), outputs
 * computed from the present inputs whenever they are read, the communication point and step
 * size checked, and under Jacobi timing (timing = 1) the outputs computed at each step and held
 * until the next. A broken rule is fmi2Error with one line in the host's logger.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "control.h"
#include "motion.h"
#include "plant.h"
#include "sensor.h"

#include "fmi2_types.h"
#include "fmi2_resources.h"

#if defined(_WIN32)
#define FMI2_EXPORT __declspec(dllexport)
#else
#define FMI2_EXPORT __attribute__((visibility("default")))
#endif

/* Tolerance on a communication point against the unit's time (s), relative to max(1, |t|). */
#define TIME_TOLERANCE 1e-9
/* The ABB controller's sample time (s): the default step, and the plant's longest internal step. */
#define SAMPLE_TIME 0.004

/* ---- variables ------------------------------------------------------------------------------ */

enum { REAL, INTEGER, BOOLEAN, STRING };
enum { PARAMETER, INPUT, OUTPUT };

typedef struct {
    unsigned vr;
    int kind, causality;
    char name[48];
    double real;
    int integer; /* Integer and Boolean */
    char *string;
    double start_real;
    int start_integer;
    char *start_string;
} Variable;

/* Every variable a unit may have, by name: a vector's three in a row (r3 reads them so). */
#define NAMES(X) \
    X(tau1) X(tau2) X(tau3) X(q1) X(q2) X(q3) X(qd1) X(qd2) X(qd3) X(tau_applied1) X(tau_applied2) \
    X(tau_applied3) X(at_limit) X(limit_joint) X(q0_1) X(q0_2) X(q0_3) X(qd0_1) X(qd0_2) X(qd0_3) X(friction) \
    X(coulomb1) X(coulomb2) X(coulomb3) X(viscous1) X(viscous2) X(viscous3) X(tau_max1) X(tau_max2) \
    X(tau_max3) X(inertia_scale) X(mass_scale1) X(mass_scale2) X(mass_scale3) X(payload) X(joint_limits) \
    X(q_min1) X(q_min2) X(q_min3) X(q_max1) X(q_max2) X(q_max3) X(substeps) X(q_meas1) X(q_meas2) X(q_meas3) \
    X(qd_meas1) X(qd_meas2) X(qd_meas3) X(resolution) X(noise_q) X(noise_qd) X(seed) X(differenced) \
    X(delay_steps) X(timing) X(q_ref1) X(q_ref2) X(q_ref3) X(qd_ref1) X(qd_ref2) X(qd_ref3) X(qdd_ref1) \
    X(qdd_ref2) X(qdd_ref3) X(friction_compensation) X(model_scale) X(q_ff1) X(q_ff2) X(q_ff3) X(qd_ff1) \
    X(qd_ff2) X(qd_ff3) X(qdd_ff1) X(qdd_ff2) X(qdd_ff3) X(wp1) X(wp2) X(wp3) X(wd1) X(wd2) X(wd3) X(wi1) \
    X(wi2) X(wi3) X(integral_max) X(tangential_max) X(position_filter) X(payload_window) X(payload_estimate) \
    X(kp1) X(kp2) X(kp3) X(kd1) X(kd2) X(kd3) X(s) X(s_ref) X(sd) X(segment) X(done) X(scenario) \
    X(scenario_file) X(phase_window) X(lead_steps)

#define ENUM(name) V_##name,
typedef enum { NAMES(ENUM) V_COUNT } Name;
#define TEXT(name) #name,
static const char *const NAME_TEXT[V_COUNT] = {NAMES(TEXT)};

typedef struct Instance Instance;

typedef struct {
    const char *name;
    int (*setup)(Instance *in);
    int (*compute)(Instance *in);
    int (*advance)(Instance *in, double t, double h);
    int feedthrough;
} UnitType;

typedef enum { INSTANTIATED, INITIALIZATION, STEP, ERROR_MODE, TERMINATED } Mode;
static const char *const MODE_NAMES[] = {"instantiated", "initialization", "step", "error", "terminated"};

struct Instance {
    const UnitType *type;
    char *name, *resources;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging;
    Variable *vars;
    int n_vars;
    Variable *slot[V_COUNT];  /* the unit's variables by name (NULL: not one of its own) */
    Variable **by_vr;         /* and by value reference */
    unsigned max_vr;
    double model[IRB_PARAMETERS + 6]; /* the thesis arm's 35 parameters, Coulomb and viscous friction */
    Mode mode;
    double time, input_time, step_size;
    int stale, configured, held;
    char error[512];      /* the last failure's message */
    char step_error[512]; /* the failed step's, in error mode */
    /* the units' configurations and memories */
    irb_plant_config plant;
    irb_plant_state plant_state;
    double applied[3];
    irb_sensor_config sensor;
    irb_sensor_state *sensor_state;
    double sensor_dt;
    irb_orbital_config orbital;
    irb_orbital_state memory, pending;
    int has_command;
    double command[4];
    double pd_k[IRB140_HOISTED], pd_fc[3], pd_beta[3], kp[3], kd[3];
    int pd_compensation;
    double *plan;
    size_t plan_len;
    irb_segment *segs;
    int n_segs;
    irb_generator generator, next_generator;
    double last_step;
};

static char *copy_string(const char *s)
{
    const size_t n = strlen(s);
    char *out = malloc(n + 1);
    if (out)
        memcpy(out, s, n + 1);
    return out;
}

/* A double as Python's repr writes it (the shortest digits that read back; fixed notation for
   exponents from -4 to 15, with ".0" on a whole number): the messages read as the Python units'.
   Eight at a time (a ring of buffers). */
static const char *num(double v)
{
    static __thread char ring[8][40]; /* one ring per thread: hosts step units in threads */
    static __thread int next = 0;
    char *out = ring[next];
    next = (next + 1) % 8;
    if (isnan(v))
        return "nan";
    if (isinf(v))
        return v > 0 ? "inf" : "-inf";
    char tmp[40];
    int digits = 1;
    for (; digits < 17; digits++) {
        snprintf(tmp, sizeof tmp, "%.*e", digits - 1, v);
        if (strtod(tmp, NULL) == v)
            break;
    }
    snprintf(tmp, sizeof tmp, "%.*e", digits - 1, v);
    const char *e = strchr(tmp, 'e');
    const int exponent = e ? atoi(e + 1) : 0;
    if (exponent >= -4 && exponent < 16) {
        const int decimals = digits - 1 - exponent > 0 ? digits - 1 - exponent : 0;
        snprintf(out, 40, "%.*f", decimals, v);
        if (!strchr(out, '.'))
            strcat(out, ".0");
    } else {
        snprintf(out, 40, "%s", tmp);
    }
    return out;
}

static void log_line(Instance *in, fmi2Status status, const char *format, ...)
{
    char message[1024], escaped[2100];
    va_list args;
    if (!in->logger || (status == fmi2OK && !in->logging))
        return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    size_t j = 0; /* every % doubled: a host that formats the message shows it as it is */
    for (const char *p = message; *p && j + 2 < sizeof escaped; p++) {
        escaped[j++] = *p;
        if (*p == '%')
            escaped[j++] = '%';
    }
    escaped[j] = 0;
    const char *category = status == fmi2Error ? "logStatusError" : (status == fmi2Fatal ? "logStatusFatal" : "logAll");
    in->logger(in->env, in->name, status, category, escaped);
}

/* fmi2Error with a message naming the call. */
static fmi2Status fail(Instance *in, const char *what, const char *format, ...)
{
    char message[800];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    log_line(in, fmi2Error, "%s: %s", what, message);
    return fmi2Error;
}

static double R(Instance *in, Name name)
{
    const Variable *v = in->slot[name];
    return v ? v->real : NAN;
}

static int I(Instance *in, Name name)
{
    const Variable *v = in->slot[name];
    return v ? v->integer : 0;
}

static const char *S(Instance *in, Name name)
{
    const Variable *v = in->slot[name];
    return v && v->string ? v->string : "";
}

static void set_r(Instance *in, Name name, double value)
{
    if (in->slot[name])
        in->slot[name]->real = value;
}

static void set_i(Instance *in, Name name, int value)
{
    if (in->slot[name])
        in->slot[name]->integer = value;
}

/* A vector's three values (first its first name). */
static void r3(Instance *in, Name first, double *out)
{
    for (int i = 0; i < 3; i++)
        out[i] = R(in, (Name)(first + i));
}

static void set_r3(Instance *in, Name first, const double *values)
{
    for (int i = 0; i < 3; i++)
        set_r(in, (Name)(first + i), values[i]);
}

static double input_age(const Instance *in)
{
    return in->time - in->input_time;
}

/* ---- checks the units' parameters share ----------------------------------------------------- */

static int finite_param(Instance *in, const char *name, double v, int non_negative)
{
    if (!isfinite(v)) {
        snprintf(in->error, sizeof in->error, "parameter %s = %s must be a finite number", name, num(v));
        return -1;
    }
    if (non_negative && v < 0.0) {
        snprintf(in->error, sizeof in->error, "parameter %s = %s must be non-negative", name, num(v));
        return -1;
    }
    return 0;
}

static int positive_param(Instance *in, const char *name, double v)
{
    if (!(isfinite(v) && v > 0.0)) {
        snprintf(in->error, sizeof in->error, "parameter %s = %s must be a positive number", name, num(v));
        return -1;
    }
    return 0;
}

static int check_vector(Instance *in, Name first, int non_negative)
{
    for (int i = 0; i < 3; i++)
        if (finite_param(in, NAME_TEXT[first + i], R(in, (Name)(first + i)), non_negative))
            return -1;
    return 0;
}

static int check_timing(Instance *in)
{
    const int timing = I(in, V_timing);
    if (timing != 0 && timing != 1) {
        snprintf(in->error, sizeof in->error, "parameter timing = %d: must be 0 (Gauss-Seidel) or 1 (Jacobi)", timing);
        return -1;
    }
    return 0;
}

static int holds_outputs(Instance *in)
{
    return in->slot[V_timing] && I(in, V_timing) == 1;
}

/* The model's 35 parameters with every mass and inertia scaled by model_scale. */
static int model_of(Instance *in, double *p35)
{
    const double scale = R(in, V_model_scale), ones[3] = {1.0, 1.0, 1.0};
    if (positive_param(in, "model_scale", scale))
        return -1;
    irb_model_parameters(in->model, scale, ones, 0.0, p35);
    return 0;
}

/* ---- the plant -------------------------------------------------------------------------------- */

static int plant_setup(Instance *in)
{
    const Name finite_vectors[] = {V_q0_1, V_qd0_1, V_q_min1, V_q_max1};
    for (int i = 0; i < 4; i++)
        if (check_vector(in, finite_vectors[i], 0))
            return -1;
    const Name non_negative[] = {V_coulomb1, V_viscous1, V_tau_max1};
    for (int i = 0; i < 3; i++)
        if (check_vector(in, non_negative[i], 1))
            return -1;
    if (positive_param(in, "inertia_scale", R(in, V_inertia_scale)) || positive_param(in, "mass_scale1", R(in, V_mass_scale1))
        || positive_param(in, "mass_scale2", R(in, V_mass_scale2)) || positive_param(in, "mass_scale3", R(in, V_mass_scale3)))
        return -1;
    const double payload = R(in, V_payload);
    if (!(isfinite(payload) && payload >= 0.0)) {
        snprintf(in->error, sizeof in->error, "parameter payload = %s must be a non-negative mass in kg", num(payload));
        return -1;
    }
    if (I(in, V_substeps) < 1) {
        snprintf(in->error, sizeof in->error, "parameter substeps = %d must be a whole number >= 1", I(in, V_substeps));
        return -1;
    }
    double lo[3], hi[3], mass_scale[3], p[IRB_PARAMETERS], q0[3], qd0[3];
    r3(in, V_q_min1, lo);
    r3(in, V_q_max1, hi);
    for (int i = 0; i < 3; i++)
        if (!(lo[i] < hi[i])) {
            snprintf(in->error, sizeof in->error,
                     "parameters q_min%d = %s and q_max%d = %s: the lower limit must be below the upper", i + 1,
                     num(lo[i]), i + 1, num(hi[i]));
            return -1;
        }
    r3(in, V_mass_scale1, mass_scale);
    irb_model_parameters(in->model, R(in, V_inertia_scale), mass_scale, payload, p);
    irb_plant_config *cfg = &in->plant;
    memset(cfg, 0, sizeof *cfg);
    irb_model_constants(p, cfg->k);
    r3(in, V_coulomb1, cfg->fc);
    r3(in, V_viscous1, cfg->beta);
    r3(in, V_tau_max1, cfg->tau_max);
    memcpy(cfg->lo, lo, sizeof lo);
    memcpy(cfg->hi, hi, sizeof hi);
    cfg->friction = I(in, V_friction) != 0;
    cfg->joint_limits = I(in, V_joint_limits) != 0;
    cfg->substeps = I(in, V_substeps);
    r3(in, V_q0_1, q0);
    r3(in, V_qd0_1, qd0);
    if (irb_plant_initial(cfg, q0, qd0, &in->plant_state) != IRB_OK) {
        for (int i = 0; i < 3; i++)
            if (!(lo[i] <= q0[i] && q0[i] <= hi[i]))
                snprintf(in->error, sizeof in->error, "initial q%d = %s rad lies outside the joint limits [%s, %s] rad",
                         i + 1, num(q0[i]), num(lo[i]), num(hi[i]));
        return -1;
    }
    in->applied[0] = in->applied[1] = in->applied[2] = 0.0;
    return 0;
}

static int plant_compute(Instance *in)
{
    const irb_plant_state *st = &in->plant_state;
    set_r3(in, V_q1, st->q);
    set_r3(in, V_qd1, st->qd);
    set_r3(in, V_tau_applied1, in->applied);
    set_i(in, V_at_limit, st->stops[0] || st->stops[1] || st->stops[2]);
    set_i(in, V_limit_joint, st->limit_hit);
    return 0;
}

static int plant_advance(Instance *in, double t, double h)
{
    (void)t;
    /* internal steps of at most 4 ms (substeps each), whatever the communication step */
    const double steps = ceil(h / SAMPLE_TIME - 1e-9);
    const int substeps = in->plant.substeps;
    in->plant.substeps = substeps * (steps > 1.0 ? (int)steps : 1);
    double tau[3];
    r3(in, V_tau1, tau);
    const int status = irb_plant_step(&in->plant, &in->plant_state, tau, h);
    in->plant.substeps = substeps;
    if (status != IRB_OK) {
        snprintf(in->error, sizeof in->error, "%s", irb_status_text(status));
        return -1;
    }
    irb_plant_saturate(&in->plant, tau, in->applied);
    return 0;
}

/* ---- the sensor ----------------------------------------------------------------------------- */

static int sensor_setup(Instance *in)
{
    if (check_timing(in))
        return -1;
    const Name names[] = {V_resolution, V_noise_q, V_noise_qd};
    for (int i = 0; i < 3; i++) {
        const double v = R(in, names[i]);
        if (!(isfinite(v) && v >= 0.0)) {
            snprintf(in->error, sizeof in->error, "sensor %s = %s: must be a finite, non-negative number", NAME_TEXT[names[i]], num(v));
            return -1;
        }
    }
    const int delay = I(in, V_delay_steps), seed = I(in, V_seed);
    if (delay < 0 || delay > IRB_SENSOR_MAX_DELAY) {
        snprintf(in->error, sizeof in->error, "sensor delay_steps = %d: must be a whole number of steps from 0 to %d", delay,
                 IRB_SENSOR_MAX_DELAY);
        return -1;
    }
    if (seed < 0) {
        snprintf(in->error, sizeof in->error, "sensor seed = %d: must be an integer from 0 to 2^64 - 1", seed);
        return -1;
    }
    irb_sensor_config *cfg = &in->sensor;
    memset(cfg, 0, sizeof *cfg);
    cfg->resolution = R(in, V_resolution);
    cfg->noise_q = R(in, V_noise_q);
    cfg->noise_qd = R(in, V_noise_qd);
    cfg->seed = (uint64_t)seed;
    cfg->differenced = I(in, V_differenced) != 0;
    cfg->delay_steps = delay;
    if (!in->sensor_state && !(in->sensor_state = malloc(sizeof(irb_sensor_state)))) {
        snprintf(in->error, sizeof in->error, "out of memory");
        return -1;
    }
    irb_sensor_start(cfg, in->sensor_state);
    in->sensor_dt = SAMPLE_TIME;
    return 0;
}

static int sensor_compute(Instance *in)
{
    double q[3], qd[3], out[6];
    if (input_age(in) > 0.0 && in->sensor_state->has_last) {
        /* read after a step with no new inputs (a Jacobi master): the point just ended's measurement */
        memcpy(out, in->sensor_state->last, sizeof out);
    } else {
        r3(in, V_q1, q);
        r3(in, V_qd1, qd);
        irb_sensor_sample(&in->sensor, in->sensor_state, q, qd, in->sensor_dt, out);
    }
    set_r3(in, V_q_meas1, out);
    set_r3(in, V_qd_meas1, out + 3);
    return 0;
}

static int sensor_advance(Instance *in, double t, double h)
{
    (void)t;
    double q[3], qd[3];
    in->sensor_dt = h;
    r3(in, V_q1, q);
    r3(in, V_qd1, qd);
    irb_sensor_commit(&in->sensor, in->sensor_state, q, qd, h);
    return 0;
}

/* ---- the controllers ------------------------------------------------------------------------ */

static int orbital_setup(Instance *in)
{
    double p[IRB_PARAMETERS];
    if (model_of(in, p))
        return -1;
    const int timing = I(in, V_timing);
    if (timing != 0 && timing != 1) {
        snprintf(in->error, sizeof in->error, "parameter timing = %d: must be 0 (Gauss-Seidel) or 1 (Jacobi)", timing);
        return -1;
    }
    irb_orbital_config *cfg = &in->orbital;
    memset(cfg, 0, sizeof *cfg);
    const Name gains[] = {V_wp1, V_wd1, V_wi1};
    const char *gain_names[] = {"wp", "wd", "wi"};
    double *into[] = {cfg->wp, cfg->wd, cfg->wi};
    for (int g = 0; g < 3; g++) {
        r3(in, gains[g], into[g]);
        for (int i = 0; i < 3; i++) {
            if (!isfinite(into[g][i])) {
                snprintf(in->error, sizeof in->error, "parameters: feedback gains %s must be three finite numbers, got (%s, %s, %s)",
                         gain_names[g], num(into[g][0]), num(into[g][1]), num(into[g][2]));
                return -1;
            }
            if (into[g][i] < 0.0) {
                snprintf(in->error, sizeof in->error, "parameters: feedback gains %s must be non-negative, got (%s, %s, %s)",
                         gain_names[g], num(into[g][0]), num(into[g][1]), num(into[g][2]));
                return -1;
            }
        }
    }
    const int delay = I(in, V_delay_steps);
    if (delay < 0 || delay > IRB_MAX_LOOP_DELAY - 1) {
        snprintf(in->error, sizeof in->error, "parameters: delay_steps = %d: must be a whole number of samples from 0 to %d", delay,
                 IRB_MAX_LOOP_DELAY - 1);
        return -1;
    }
    const Name bounds[] = {V_integral_max, V_tangential_max};
    for (int b = 0; b < 2; b++) {
        const double v = R(in, bounds[b]);
        if (!(isfinite(v) && v >= 0.0)) {
            snprintf(in->error, sizeof in->error, "parameters: %s = %s: must be a finite, non-negative number",
                     NAME_TEXT[bounds[b]], num(v));
            return -1;
        }
    }
    const double filter = R(in, V_position_filter);
    if (!(filter > 0.0 && filter <= 1.0)) {
        snprintf(in->error, sizeof in->error, "parameters: position_filter = %s: must lie in (0, 1]", num(filter));
        return -1;
    }
    r3(in, V_tau_max1, cfg->tau_max);
    for (int i = 0; i < 3; i++)
        if (!(isfinite(cfg->tau_max[i]) && cfg->tau_max[i] >= 0.0)) {
            snprintf(in->error, sizeof in->error, "parameters: tau_max = (%s, %s, %s): must be three finite, non-negative torques (0: none)",
                     num(cfg->tau_max[0]), num(cfg->tau_max[1]), num(cfg->tau_max[2]));
            return -1;
        }
    irb_orbital_model(cfg, p);
    memcpy(cfg->fc, in->model + IRB_PARAMETERS, 3 * sizeof(double));
    memcpy(cfg->beta, in->model + IRB_PARAMETERS + 3, 3 * sizeof(double));
    cfg->loop_delay = timing + delay;
    cfg->integral_max = R(in, V_integral_max);
    cfg->tangential_max = R(in, V_tangential_max);
    cfg->position_filter = filter;
    cfg->payload = R(in, V_payload);
    cfg->payload_window = R(in, V_payload_window);
    cfg->friction_compensation = I(in, V_friction_compensation) != 0;
    irb_orbital_start(&in->memory);
    in->has_command = 0;
    return 0;
}

/* The law at the present inputs: its torque and payload into out[4], its memory into *next. */
static void orbital_law(Instance *in, double *out, irb_orbital_state *next)
{
    double q[3], qd[3], q_ref[3], qd_ref[3], qdd_ref[3], ff[9];
    r3(in, V_q1, q);
    r3(in, V_qd1, qd);
    r3(in, V_q_ref1, q_ref);
    r3(in, V_qd_ref1, qd_ref);
    r3(in, V_qdd_ref1, qdd_ref);
    r3(in, V_q_ff1, ff);
    r3(in, V_qd_ff1, ff + 3);
    r3(in, V_qdd_ff1, ff + 6);
    irb_orbital_torque(&in->orbital, &in->memory, q, qd, q_ref, qd_ref, qdd_ref, ff, in->step_size, out, next);
    out[3] = next->payload;
}

static int orbital_compute(Instance *in)
{
    double out[4];
    const int jacobi = I(in, V_timing) == 1;
    if (in->has_command && (jacobi || input_age(in) > 0.0)) {
        /* Jacobi: the torque computed at the last step, for this interval; Gauss-Seidel read after
           a step with no new inputs: the torque of those inputs */
        memcpy(out, in->command, sizeof out);
    } else {
        orbital_law(in, out, &in->pending);
    }
    set_r3(in, V_tau1, out);
    set_r(in, V_payload_estimate, out[3]);
    return 0;
}

static int orbital_advance(Instance *in, double t, double h)
{
    (void)t;
    if (I(in, V_timing) == 1) {
        double out[4];
        orbital_law(in, out, &in->pending); /* acts over the next interval */
        in->memory = in->pending;
        memcpy(in->command, out, sizeof out);
    } else {
        r3(in, V_tau1, in->command); /* computed before the step */
        in->memory = in->pending;
        in->command[3] = in->memory.payload;
    }
    in->has_command = 1;
    in->step_size = h;
    return 0;
}

static int pd_setup(Instance *in)
{
    double p[IRB_PARAMETERS];
    if (check_timing(in) || model_of(in, p) || check_vector(in, V_kp1, 1) || check_vector(in, V_kd1, 1))
        return -1;
    irb_model_constants(p, in->pd_k);
    memcpy(in->pd_fc, in->model + IRB_PARAMETERS, 3 * sizeof(double));
    memcpy(in->pd_beta, in->model + IRB_PARAMETERS + 3, 3 * sizeof(double));
    r3(in, V_kp1, in->kp);
    r3(in, V_kd1, in->kd);
    in->pd_compensation = I(in, V_friction_compensation) != 0;
    return 0;
}

static int pd_compute(Instance *in)
{
    double q[3], qd[3], q_ref[3], qd_ref[3], tau[3];
    r3(in, V_q1, q);
    r3(in, V_qd1, qd);
    r3(in, V_q_ref1, q_ref);
    r3(in, V_qd_ref1, qd_ref);
    irb_pd_torque(in->pd_k, in->pd_fc, in->pd_beta, in->kp, in->kd, in->pd_compensation, q, qd, q_ref, qd_ref, tau);
    set_r3(in, V_tau1, tau);
    return 0;
}

static int no_advance(Instance *in, double t, double h)
{
    (void)in, (void)t, (void)h;
    return 0;
}

/* ---- the trajectory --------------------------------------------------------------------------- */

/* The whole of a file under the resources folder (or an absolute path), NUL-terminated; NULL
   with in->error set where it cannot be read. */
static char *read_file(Instance *in, const char *relative, size_t *size)
{
    char path[4096];
    const int absolute = relative[0] == '/' || (relative[0] && relative[1] == ':');
    snprintf(path, sizeof path, "%s%s%s", absolute ? "" : in->resources, absolute ? "" : "/", relative);
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(in->error, sizeof in->error, "cannot read %.400s: %.80s", path, strerror(errno));
        return NULL;
    }
    char *data = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n + 4096 + 1 > cap) {
            cap = 2 * (n + 4096 + 1);
            char *grown = realloc(data, cap);
            if (!grown) {
                free(data);
                fclose(f);
                snprintf(in->error, sizeof in->error, "out of memory reading %.400s", path);
                return NULL;
            }
            data = grown;
        }
        const size_t got = fread(data + n, 1, 4096, f);
        n += got;
        if (got < 4096)
            break;
    }
    fclose(f);
    data[n] = 0;
    if (size)
        *size = n;
    return data;
}

static int trajectory_setup(Instance *in)
{
    const double window = R(in, V_phase_window);
    if (finite_param(in, "phase_window", window, 1) || check_timing(in))
        return -1;
    const int lead = I(in, V_lead_steps);
    if (lead < 0 || lead > 16) {
        snprintf(in->error, sizeof in->error, "parameter lead_steps = %d must be a whole number of samples from 0 to 16", lead);
        return -1;
    }
    char *packaged = read_file(in, "scenario.toml", NULL);
    if (!packaged)
        return -1;
    /* The plan was made at export from resources/scenario.toml: a scenario given by parameter must be that one. */
    const char *given = S(in, V_scenario), *file = S(in, V_scenario_file);
    char *text = NULL;
    const char *what = NULL;
    if (given[0]) {
        int blank = 1;
        for (const char *p = given; *p; p++)
            blank &= *p == ' ' || *p == '\t' || *p == '\n' || *p == '\r';
        if (!blank)
            what = "parameter scenario";
    }
    if (!what && file[0]) {
        text = read_file(in, file, NULL);
        if (!text) {
            free(packaged);
            return -1;
        }
        what = "parameter scenario_file";
    }
    const int differs = what && strcmp(text ? text : given, packaged) != 0;
    free(text);
    free(packaged);
    if (differs) {
        snprintf(in->error, sizeof in->error,
                 "%s is not the scenario this native unit was exported with (resources/scenario.toml): it plays the plan "
                 "made then (resources/plan.bin); export the unit for that scenario (irb140 build-fmus --native --scenario)",
                 what);
        return -1;
    }
    size_t bytes;
    char *plan = read_file(in, "plan.bin", &bytes);
    if (!plan)
        return -1;
    free(in->plan);
    free(in->segs);
    in->plan = NULL, in->segs = NULL;
    const size_t n = bytes / sizeof(double);
    double *doubles = malloc(n * sizeof(double) + 1);
    if (!doubles) {
        free(plan);
        snprintf(in->error, sizeof in->error, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < n; i++) { /* little-endian doubles */
        uint64_t bits = 0;
        for (int b = 7; b >= 0; b--)
            bits = (bits << 8) | (unsigned char)plan[8 * i + (size_t)b];
        memcpy(&doubles[i], &bits, sizeof bits);
    }
    free(plan);
    const int count = bytes % sizeof(double) == 0 ? irb_plan_segments(doubles, n) : -1;
    if (count < 1) {
        free(doubles);
        snprintf(in->error, sizeof in->error, "resources/plan.bin is not a packed plan");
        return -1;
    }
    in->segs = malloc((size_t)count * sizeof(irb_segment));
    if (!in->segs) {
        free(doubles);
        snprintf(in->error, sizeof in->error, "out of memory");
        return -1;
    }
    in->plan = doubles;
    in->plan_len = n;
    irb_plan_unpack(doubles, n, in->segs, count, &in->n_segs);
    irb_motion_start(in->segs, &in->generator);
    in->last_step = 0.0;
    return 0;
}

static int trajectory_compute(Instance *in)
{
    double q[3], qd[3];
    r3(in, V_q1, q);
    r3(in, V_qd1, qd);
    const double age = input_age(in);
    if (age > 0.0) /* inputs set at an earlier point: extrapolated to this one with qd */
        for (int i = 0; i < 3; i++)
            q[i] = q[i] + age * qd[i];
    const double lead = (I(in, V_lead_steps) + 0.5) * in->step_size;
    irb_reference r;
    const int status = irb_motion_reference(in->segs, in->n_segs, &in->generator, q, in->last_step, R(in, V_phase_window),
                                            lead, &r, &in->next_generator);
    if (status != IRB_OK) {
        snprintf(in->error, sizeof in->error, "the reference at q = (%s, %s, %s): %s", num(q[0]), num(q[1]), num(q[2]),
                 irb_status_text(status));
        return -1;
    }
    set_r3(in, V_q_ref1, r.q);
    set_r3(in, V_qd_ref1, r.qd);
    set_r3(in, V_qdd_ref1, r.qdd);
    set_r(in, V_s, r.s);
    set_r(in, V_s_ref, r.s_ref);
    set_r(in, V_sd, r.sd);
    set_i(in, V_segment, r.segment);
    set_i(in, V_done, r.done);
    set_r3(in, V_q_ff1, r.q_ff);
    set_r3(in, V_qd_ff1, r.qd_ff);
    set_r3(in, V_qdd_ff1, r.qdd_ff);
    return 0;
}

static int trajectory_advance(Instance *in, double t, double h)
{
    (void)t;
    in->generator = in->next_generator; /* the state of the point just computed (outputs are fresh) */
    in->last_step = in->step_size = h;
    return 0;
}

static const UnitType UNITS[] = {
    {"plant", plant_setup, plant_compute, plant_advance, 0},
    {"sensor", sensor_setup, sensor_compute, sensor_advance, 1},
    {"controller", orbital_setup, orbital_compute, orbital_advance, 1},
    {"pd_controller", pd_setup, pd_compute, no_advance, 1},
    {"trajectory", trajectory_setup, trajectory_compute, trajectory_advance, 1},
};

/* ---- the unit's description (resources/irb140_native.txt) ------------------------------------ */

static int hex_double(const char *text, double *out)
{
    char *end;
    errno = 0;
    const unsigned long long bits = strtoull(text, &end, 16);
    if (errno || end == text)
        return -1;
    const uint64_t b = (uint64_t)bits;
    memcpy(out, &b, sizeof b);
    return 0;
}

static char *hex_string(const char *text)
{
    const size_t n = strlen(text) / 2;
    char *out = malloc(n + 1);
    if (!out)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        char byte[3] = {text[2 * i], text[2 * i + 1], 0};
        out[i] = (char)strtol(byte, NULL, 16);
    }
    out[n] = 0;
    return out;
}

/* Read the description: "unit NAME", "model HEX..." (the 41 numbers), then per variable
   "var VR KIND CAUSALITY NAME START" (kind r, i, b, s; causality p, i, o; START the hex of the
   IEEE bits, a decimal integer, or the hex of a string's bytes, "-" for an empty one). */
static int describe(Instance *in, char *error, size_t size)
{
    char *text = read_file(in, "irb140_native.txt", NULL);
    if (!text) {
        snprintf(error, size, "%s", in->error);
        return -1;
    }
    int count = 0, models = 0;
    for (char *p = text; *p; p++)
        count += *p == '\n';
    in->vars = calloc((size_t)count + 1, sizeof(Variable));
    if (!in->vars) {
        free(text);
        snprintf(error, size, "out of memory");
        return -1;
    }
    for (char *line = text, *next; line && *line; line = next) {
        next = strchr(line, '\n');
        if (next)
            *next++ = 0;
        if (next && next > line + 1 && next[-2] == '\r')
            next[-2] = 0;
        char word[16], kind[4], causality[4], name[48], start[1 << 12];
        if (sscanf(line, "unit %47s", name) == 1) {
            in->type = NULL;
            for (size_t u = 0; u < sizeof UNITS / sizeof UNITS[0]; u++)
                if (strcmp(UNITS[u].name, name) == 0)
                    in->type = &UNITS[u];
            if (!in->type) {
                snprintf(error, size, "resources/irb140_native.txt names unit %s, which this binary does not have", name);
                free(text);
                return -1;
            }
        } else if (strncmp(line, "model ", 6) == 0) {
            char *at = line + 6;
            for (models = 0; models < IRB_PARAMETERS + 6; models++) {
                while (*at == ' ')
                    at++;
                if (!*at || hex_double(at, &in->model[models]))
                    break;
                while (*at && *at != ' ')
                    at++;
            }
        } else if (sscanf(line, "%15s", word) == 1 && strcmp(word, "var") == 0) {
            Variable *v = &in->vars[in->n_vars];
            start[0] = 0;
            if (sscanf(line, "var %u %3s %3s %47s %4095s", &v->vr, kind, causality, name, start) < 4) {
                snprintf(error, size, "resources/irb140_native.txt: a malformed line: %.60s", line);
                free(text);
                return -1;
            }
            snprintf(v->name, sizeof v->name, "%s", name);
            v->kind = kind[0] == 'r' ? REAL : kind[0] == 'i' ? INTEGER : kind[0] == 'b' ? BOOLEAN : STRING;
            v->causality = causality[0] == 'p' ? PARAMETER : causality[0] == 'i' ? INPUT : OUTPUT;
            if (v->kind == REAL)
                hex_double(start, &v->start_real);
            else if (v->kind == STRING)
                v->start_string = hex_string(strcmp(start, "-") == 0 ? "" : start);
            else
                v->start_integer = (int)strtol(start, NULL, 10);
            in->n_vars++;
        }
    }
    free(text);
    if (!in->type || models != IRB_PARAMETERS + 6 || in->n_vars == 0) {
        snprintf(error, size, "resources/irb140_native.txt does not describe a unit (unit, model and variables)");
        return -1;
    }
    for (int i = 0; i < in->n_vars; i++) {
        Variable *v = &in->vars[i];
        int known = -1;
        for (int n = 0; n < V_COUNT; n++)
            if (strcmp(NAME_TEXT[n], v->name) == 0)
                known = n;
        if (known < 0) {
            snprintf(error, size, "resources/irb140_native.txt names variable %s, which no native unit has", v->name);
            return -1;
        }
        in->slot[known] = v;
        in->max_vr = v->vr > in->max_vr ? v->vr : in->max_vr;
    }
    in->by_vr = calloc((size_t)in->max_vr + 1, sizeof(Variable *));
    if (!in->by_vr) {
        snprintf(error, size, "out of memory");
        return -1;
    }
    for (int i = 0; i < in->n_vars; i++)
        in->by_vr[in->vars[i].vr] = &in->vars[i];
    return 0;
}

/* Every variable at its start value, the unit instantiated. */
static int start_values(Instance *in)
{
    for (int i = 0; i < in->n_vars; i++) {
        Variable *v = &in->vars[i];
        v->real = v->start_real;
        v->integer = v->start_integer;
        free(v->string);
        v->string = NULL;
        if (v->kind == STRING && !(v->string = copy_string(v->start_string ? v->start_string : "")))
            return -1;
    }
    in->mode = INSTANTIATED;
    in->time = in->input_time = 0.0;
    in->step_size = SAMPLE_TIME;
    in->stale = 1;
    in->configured = 0;
    in->held = 0;
    in->has_command = 0;
    in->error[0] = in->step_error[0] = 0;
    return 0;
}

/* ---- the contract --------------------------------------------------------------------------- */

static fmi2Status require(Instance *in, const char *what, int modes)
{
    if (modes & (1 << in->mode))
        return fmi2OK;
    if (in->mode == ERROR_MODE && in->step_error[0])
        return fail(in, what, "%s is not allowed when the unit is error (%s)", what, in->step_error);
    return fail(in, what, "%s is not allowed when the unit is %s", what, MODE_NAMES[in->mode]);
}

static int configure(Instance *in)
{
    if (in->configured)
        return 0;
    in->error[0] = 0;
    if (in->type->setup(in))
        return -1;
    in->configured = 1;
    in->stale = 1;
    return 0;
}

/* The outputs brought up to date (in initialization, step or error mode). */
static int refresh(Instance *in)
{
    if (in->mode != INITIALIZATION && in->mode != STEP && in->mode != ERROR_MODE)
        return 0;
    if (configure(in))
        return -1;
    if (in->stale) {
        in->error[0] = 0;
        if (in->type->compute(in))
            return -1;
        in->stale = 0;
    }
    return 0;
}

static Instance *instance(fmi2Component c)
{
    return (Instance *)c;
}


FMI2_EXPORT const char *fmi2GetTypesPlatform(void)
{
    return "default";
}

FMI2_EXPORT const char *fmi2GetVersion(void)
{
    return "2.0";
}

static void free_instance(Instance *in)
{
    if (!in)
        return;
    for (int i = 0; i < in->n_vars; i++) {
        free(in->vars[i].string);
        free(in->vars[i].start_string);
    }
    free(in->vars);
    free(in->by_vr);
    free(in->sensor_state);
    free(in->plan);
    free(in->segs);
    free(in->name);
    free(in->resources);
    free(in);
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    if (!functions)
        return NULL;
    Instance *in = calloc(1, sizeof(Instance));
    if (!in)
        return NULL;
    in->logger = functions->logger;
    in->env = functions->componentEnvironment;
    in->logging = loggingOn;
    in->name = copy_string(instanceName ? instanceName : "");
    if (fmuType != fmi2CoSimulation) {
        fail(in, "fmi2Instantiate", "this FMU supports co-simulation only");
        free_instance(in);
        return NULL;
    }
    if (!fmuResourceLocation) {
        fail(in, "fmi2Instantiate", "no resource location");
        free_instance(in);
        return NULL;
    }
    in->resources = resource_path(fmuResourceLocation);
    char error[512], guid[128] = "";
    if (!in->name || !in->resources || describe(in, error, sizeof error)) {
        fail(in, "fmi2Instantiate", "%s", in->resources ? error : "out of memory");
        free_instance(in);
        return NULL;
    }
    char *record = read_file(in, "irb140_guid.txt", NULL);
    if (record) {
        sscanf(record, "%127s", guid);
        free(record);
    }
    if (!fmuGUID || strcmp(fmuGUID, guid) != 0) {
        fail(in, "fmi2Instantiate", "GUID %s does not match this FMU's %s", fmuGUID ? fmuGUID : "(null)", guid);
        free_instance(in);
        return NULL;
    }
    if (start_values(in)) {
        fail(in, "fmi2Instantiate", "out of memory");
        free_instance(in);
        return NULL;
    }
    return in;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c)
{
    free_instance(instance(c));
}

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[])
{
    (void)nCategories, (void)categories;
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    in->logging = loggingOn;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (require(in, "fmi2SetupExperiment", 1 << INSTANTIATED) != fmi2OK)
        return fmi2Error;
    if (!isfinite(startTime))
        return fail(in, "fmi2SetupExperiment", "start time %s is not finite", num(startTime));
    in->time = in->input_time = startTime;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (require(in, "fmi2EnterInitializationMode", 1 << INSTANTIATED) != fmi2OK)
        return fmi2Error;
    in->mode = INITIALIZATION;
    in->stale = 1;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (require(in, "fmi2ExitInitializationMode", 1 << INITIALIZATION) != fmi2OK)
        return fmi2Error;
    if (configure(in))
        return fail(in, "fmi2ExitInitializationMode", "%s", in->error);
    in->mode = STEP;
    in->stale = 1;
    if (refresh(in))
        return fail(in, "fmi2ExitInitializationMode", "%s", in->error);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (require(in, "fmi2DoStep", 1 << STEP) != fmi2OK)
        return fmi2Error;
    if (!(isfinite(h) && h > 0.0))
        return fail(in, "fmi2DoStep", "step size %s must be a positive number of seconds", num(h));
    if (!(isfinite(t) && fabs(t - in->time) <= TIME_TOLERANCE * (fabs(in->time) > 1.0 ? fabs(in->time) : 1.0)))
        return fail(in, "fmi2DoStep", "communication point %s is not the unit's time %s", num(t), num(in->time));
    if (in->held) /* the inputs set since the last step count now */
        in->held = 0, in->stale = 1;
    if (refresh(in))
        return fail(in, "fmi2DoStep", "%s", in->error);
    in->error[0] = 0;
    if (in->type->advance(in, t, h)) {
        in->mode = ERROR_MODE;
        snprintf(in->step_error, sizeof in->step_error, "%s", in->error);
        return fail(in, "fmi2DoStep", "%s", in->error);
    }
    in->time = t + h;
    in->stale = 1;
    if (holds_outputs(in)) {
        if (refresh(in)) /* the next point's outputs, from this step's inputs */
            return fail(in, "fmi2DoStep", "%s", in->error);
        in->held = 1;
    }
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (require(in, "fmi2Terminate", (1 << INITIALIZATION) | (1 << STEP) | (1 << ERROR_MODE)) != fmi2OK)
        return fmi2Error;
    in->mode = TERMINATED;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (start_values(in))
        return fail(in, "fmi2Reset", "out of memory");
    return fmi2OK;
}

/* The variables of a list of value references, checked for their type: NULL (and an error
   logged) where one does not exist or has another type. */
static Variable *lookup(Instance *in, const char *what, fmi2ValueReference vr, int kind)
{
    static const char *const KINDS[] = {"Real", "Integer", "Boolean", "String"};
    Variable *v = vr <= in->max_vr ? in->by_vr[vr] : NULL;
    if (!v) {
        fail(in, what, "no variable has the value reference %u", vr);
        return NULL;
    }
    if (v->kind != kind) {
        fail(in, what, "%s (value reference %u) is a %s, not a %s", v->name, vr, KINDS[v->kind], KINDS[kind]);
        return NULL;
    }
    return v;
}

static fmi2Status get_values(fmi2Component c, const char *what, const fmi2ValueReference vr[], size_t n, void *values,
                             int kind)
{
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (n == 0)
        return fmi2OK;
    if (!vr || !values)
        return fail(in, what, "a value-reference or value array is NULL");
    for (size_t i = 0; i < n; i++)
        if (!lookup(in, what, vr[i], kind))
            return fmi2Error;
    if (in->stale && refresh(in))
        return fail(in, what, "%s", in->error);
    for (size_t i = 0; i < n; i++) {
        const Variable *v = lookup(in, what, vr[i], kind);
        if (kind == REAL)
            ((fmi2Real *)values)[i] = v->real;
        else if (kind == INTEGER)
            ((fmi2Integer *)values)[i] = v->integer;
        else if (kind == BOOLEAN)
            ((fmi2Boolean *)values)[i] = v->integer ? fmi2True : fmi2False;
        else
            ((fmi2String *)values)[i] = v->string ? v->string : "";
    }
    return fmi2OK;
}

static fmi2Status set_values(fmi2Component c, const char *what, const fmi2ValueReference vr[], size_t n,
                             const void *values, int kind)
{
    Instance *in = instance(c);
    if (!in)
        return fmi2Error;
    if (n == 0)
        return fmi2OK;
    if (!vr || !values)
        return fail(in, what, "a value-reference or value array is NULL");
    if (in->mode == TERMINATED)
        return fail(in, what, "setting a value is not allowed when the unit is terminated");
    int inputs_only = 1, fixed = 0;
    for (size_t i = 0; i < n; i++) {
        const Variable *v = lookup(in, what, vr[i], kind);
        if (!v)
            return fmi2Error;
        if (v->causality == OUTPUT)
            return fail(in, what, "%s is an output: it cannot be set", v->name);
        if (v->causality == PARAMETER && in->mode != INSTANTIATED && in->mode != INITIALIZATION)
            return fail(in, what, "%s is a fixed parameter: it cannot be set after initialisation", v->name);
        if (kind == REAL && !isfinite(((const fmi2Real *)values)[i]))
            return fail(in, what, "%s = %s is not a finite number", v->name, num(((const fmi2Real *)values)[i]));
        inputs_only &= v->causality == INPUT;
        fixed |= v->causality == PARAMETER;
    }
    for (size_t i = 0; i < n; i++) {
        Variable *v = lookup(in, what, vr[i], kind);
        if (kind == REAL) {
            v->real = ((const fmi2Real *)values)[i];
        } else if (kind == INTEGER) {
            v->integer = ((const fmi2Integer *)values)[i];
        } else if (kind == BOOLEAN) {
            v->integer = ((const fmi2Boolean *)values)[i] != fmi2False;
        } else {
            const char *s = ((const fmi2String *)values)[i];
            char *copy = copy_string(s ? s : "");
            if (!copy)
                return fail(in, what, "out of memory");
            free(v->string);
            v->string = copy;
        }
    }
    in->input_time = in->time;
    if (in->held && inputs_only)
        return fmi2OK; /* Jacobi timing: the outputs stand; the inputs count at the next step */
    if (fixed)
        in->configured = 0;
    if (fixed || in->type->feedthrough)
        in->stale = 1;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    return get_values(c, "fmi2GetReal", vr, n, value, REAL);
}

FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    return get_values(c, "fmi2GetInteger", vr, n, value, INTEGER);
}

FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    return get_values(c, "fmi2GetBoolean", vr, n, value, BOOLEAN);
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    return get_values(c, "fmi2GetString", vr, n, value, STRING);
}

FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    return set_values(c, "fmi2SetReal", vr, n, value, REAL);
}

FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    return set_values(c, "fmi2SetInteger", vr, n, value, INTEGER);
}

FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    return set_values(c, "fmi2SetBoolean", vr, n, value, BOOLEAN);
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[])
{
    return set_values(c, "fmi2SetString", vr, n, value, STRING);
}

static fmi2Status unsupported(fmi2Component c, const char *what)
{
    Instance *in = instance(c);
    if (in)
        fail(in, what, "%s is not supported by this FMU", what);
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep");
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)s;
    return unsupported(c, "fmi2GetFMUstate");
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{
    (void)s;
    return unsupported(c, "fmi2SetFMUstate");
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)s;
    return unsupported(c, "fmi2FreeFMUstate");
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{
    (void)s, (void)n;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{
    (void)s, (void)b, (void)n;
    return unsupported(c, "fmi2SerializeFMUstate");
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{
    (void)b, (void)n, (void)s;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}

FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                                    const fmi2ValueReference z[], size_t nz, const fmi2Real du[],
                                                    fmi2Real dz[])
{
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                   const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives (canInterpolateInputs is false)");
}

FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                                    const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0)");
}

/* The steps are synchronous: there is no pending status to ask for. */
FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)c, (void)s, (void)value;
    return fmi2Discard;
}
