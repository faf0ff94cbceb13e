/* The version-independent FMU instance: see instance.h. Behaviour (as the pythonfmu FMU's, see
 * fmu_build/slave.py): outputs follow the inputs (direct feedthrough), evaluated on read after a
 * change, at exitInitializationMode and at every doStep; parameters are fixed (settable only
 * before exitInitializationMode); bad inputs or parameters give fmi*Discard in co-simulation and
 * fmi*Error in model exchange, keep the last valid outputs and log a message naming the variable
 * and its value. */
#include "instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__clang__) || !defined(__GNUC__) /* GCC: -ffp-contract=off, implied by -std=c99 */
#pragma STDC FP_CONTRACT OFF
#endif

static const double START_REAL[GR_N_VARIABLES] = GR_START_REAL;
static const char *const MODE_NAME[] = {"instantiated", "initialization", "step", "event",
                                        "continuous-time", "terminated"};

static const char *mode_name(int mode) {
    int k;
    for (k = 0; k < 6; k++) if (mode == 1 << k) return MODE_NAME[k];
    return "unknown";
}

void gr_log(GrInstance *x, int status, const char *category, const char *format, ...) {
    char message[GR_MESSAGE_SIZE];
    va_list args;
    if (x->log == NULL || (status == GR_OK && !x->logging_on)) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    x->log(x, status, category, message);
}

void gr_init(GrInstance *x, const char *name, int model_exchange, int logging_on, const char *prefix,
             GrLogger *log) {
    memset(x, 0, sizeof *x);
    strncpy(x->name, name, GR_NAME_SIZE - 1);
    x->model_exchange = model_exchange;
    x->logging_on = logging_on;
    x->prefix = prefix;
    x->log = log;
    gr_reset(x);
}

static int bad_status(const GrInstance *x) {
    return x->model_exchange ? GR_ERROR : GR_DISCARD;
}

static int law_code(const char *text) {
    if (strcmp(text, "dry") == 0) return GR_LAW_DRY;
    if (strcmp(text, "suspension") == 0) return GR_LAW_SUSPENSION;
    return GR_LAW_INVALID;
}

/* Evaluate the law at the current values; on failure keep the outputs and log why. */
static int refresh(GrInstance *x) {
    const double *r = x->d.real;
    const double degrees = 180.0 / 3.14159265358979323846;
    GrParams p;
    GrOutputs out;
    char msg[GR_MESSAGE_SIZE];
    p.law = law_code(x->d.law);
    p.mu1 = r[VR_mu1]; p.mu2 = r[VR_mu2]; p.I0 = r[VR_I0]; p.J0 = r[VR_J0]; p.M = r[VR_M];
    p.Gamma = r[VR_Gamma]; p.grain_diameter = r[VR_grain_diameter];
    p.grain_density = r[VR_grain_density]; p.fluid_density = GR_FLUID_DENSITY;
    x->d.stale = 0;
    if (!x->d.params_checked) {
        x->d.real[VR_delta_S] = atan(r[VR_mu1]) * degrees;
        x->d.real[VR_delta_D] = atan(r[VR_mu2]) * degrees;
        x->d.params_checked = !gr_check_params(&p, x->d.law, msg, sizeof msg);
    }
    if (!x->d.params_checked
        || gr_evaluate(&p, r[VR_shear_rate], r[VR_pressure], r[VR_fluid_viscosity], &out, msg, sizeof msg)) {
        x->d.valid = 0;
        gr_log(x, GR_ERROR, "logStatusError", "%s; the outputs keep their last valid values", msg);
        return bad_status(x);
    }
    x->d.real[VR_mu] = out.mu;
    x->d.real[VR_shear_stress] = out.shear_stress;
    x->d.real[VR_effective_viscosity] = out.effective_viscosity;
    x->d.real[VR_inertial_number] = out.inertial_number;
    x->d.real[VR_viscous_number] = out.viscous_number;
    x->d.real[VR_weissenberg_number] = out.weissenberg_number;
    x->d.regime = out.regime;
    x->d.valid = 1;
    return GR_OK;
}

/* Outputs current with the inputs: evaluated if something changed since the last evaluation. */
static int current(GrInstance *x) {
    if (x->d.mode == GR_INSTANTIATED || x->d.mode == GR_TERMINATED) return GR_OK;
    if (x->d.stale) return refresh(x);
    return x->d.valid ? GR_OK : bad_status(x);
}

void gr_reset(GrInstance *x) {
    memset(&x->d, 0, sizeof x->d);
    memcpy(x->d.token, GR_INSTANTIATION_TOKEN, sizeof x->d.token);
    memcpy(x->d.real, START_REAL, sizeof x->d.real);
    strncpy(x->d.law, GR_START_LAW, GR_LAW_TEXT - 1);
    x->d.mode = GR_INSTANTIATED;
    refresh(x); /* start values of the outputs: the law at the start values */
}

int gr_allowed(GrInstance *x, const char *call, int modes) {
    if (x->d.mode & modes) return 1;
    gr_log(x, GR_ERROR, "logStatusError", "%s%s may not be called in %s mode", x->prefix, call,
           mode_name(x->d.mode));
    return 0;
}

/* The variable of `vr` if it is of `kind`; NULL (and a message) otherwise. */
static const GrVariable *variable(GrInstance *x, unsigned vr, int kind, const char *kind_name) {
    if (vr < GR_N_VARIABLES && GR_VARIABLES[vr].kind == kind) return &GR_VARIABLES[vr];
    gr_log(x, GR_ERROR, "logStatusError", "no %s variable with value reference %u", kind_name, vr);
    return NULL;
}

/* 1 if `var` may be set now; 0 if it never can (logged); -1 if it is a fixed parameter and the
 * instance is past initialization (the caller logs it with the refused value). */
static int settable(GrInstance *x, const GrVariable *var) {
    if (var->causality == GR_INPUT) return 1;
    if (var->causality != GR_PARAMETER) {
        gr_log(x, GR_ERROR, "logStatusError", "variable %s (%s) cannot be set", var->name,
               var->causality == GR_OUTPUT ? "output" : "calculatedParameter");
        return 0;
    }
    return x->d.mode & (GR_INSTANTIATED | GR_INITIALIZATION) ? 1 : -1;
}

#define FIXED_MESSAGE "parameter %s is fixed: it can be set only before %sExitInitializationMode; the value "

#define SET_MODES (GR_INSTANTIATED | GR_INITIALIZATION | GR_STEP | GR_EVENT | GR_CONTINUOUS)
#define GET_MODES (GR_INITIALIZATION | GR_STEP | GR_EVENT | GR_CONTINUOUS | GR_TERMINATED)

int gr_set_real(GrInstance *x, const unsigned vr[], size_t n, const double v[]) {
    int status = GR_OK;
    size_t k;
    if (!gr_allowed(x, "SetReal", SET_MODES)) return GR_ERROR;
    for (k = 0; k < n; k++) {
        const GrVariable *var = variable(x, vr[k], GR_REAL, "Real");
        int ok = var == NULL ? 0 : settable(x, var);
        if (ok < 0)
            gr_log(x, GR_ERROR, "logStatusError", FIXED_MESSAGE "%.17g is ignored", var->name, x->prefix, v[k]);
        if (ok <= 0) { status = GR_ERROR; continue; }
        x->d.real[vr[k]] = v[k];
        x->d.stale = 1;
        if (var->causality == GR_PARAMETER) x->d.params_checked = 0;
    }
    return status;
}

int gr_get_real(GrInstance *x, const unsigned vr[], size_t n, double v[]) {
    int status;
    size_t k;
    if (!gr_allowed(x, "GetReal", GET_MODES)) return GR_ERROR;
    status = current(x);
    for (k = 0; k < n; k++) {
        if (vr[k] == GR_VR_TIME) { v[k] = x->d.time; continue; }
        if (variable(x, vr[k], GR_REAL, "Real") == NULL) { status = GR_ERROR; v[k] = 0.0; continue; }
        v[k] = x->d.real[vr[k]];
    }
    return status;
}

int gr_set_integer(GrInstance *x, const unsigned vr[], size_t n, const int v[]) {
    int status = GR_OK;
    size_t k;
    (void)v;
    if (!gr_allowed(x, "SetInteger", SET_MODES)) return GR_ERROR;
    for (k = 0; k < n; k++) {
        const GrVariable *var = variable(x, vr[k], GR_INTEGER, "Integer");
        if (var != NULL) settable(x, var); /* logs why: the one Integer is an output */
        status = GR_ERROR;
    }
    return status;
}

int gr_get_integer(GrInstance *x, const unsigned vr[], size_t n, int v[]) {
    int status;
    size_t k;
    if (!gr_allowed(x, "GetInteger", GET_MODES)) return GR_ERROR;
    status = current(x);
    for (k = 0; k < n; k++) {
        if (variable(x, vr[k], GR_INTEGER, "Integer") == NULL) { status = GR_ERROR; v[k] = 0; continue; }
        v[k] = x->d.regime; /* the one Integer variable */
    }
    return status;
}

int gr_set_string(GrInstance *x, const unsigned vr[], size_t n, const char *const v[]) {
    int status = GR_OK;
    size_t k;
    if (!gr_allowed(x, "SetString", SET_MODES)) return GR_ERROR;
    for (k = 0; k < n; k++) {
        const GrVariable *var = variable(x, vr[k], GR_STRING, "String");
        const char *value = v[k] == NULL ? "" : v[k];
        int ok = var == NULL ? 0 : settable(x, var);
        if (ok < 0) gr_log(x, GR_ERROR, "logStatusError", FIXED_MESSAGE "'%s' is ignored", var->name, x->prefix, value);
        if (ok <= 0) { status = GR_ERROR; continue; }
        if (strlen(value) >= GR_LAW_TEXT) {
            gr_log(x, GR_ERROR, "logStatusError", "law must be one of ('dry', 'suspension'), got a "
                   "string of %lu characters; the value is ignored", (unsigned long)strlen(value));
            status = GR_ERROR;
            continue;
        }
        strcpy(x->d.law, value); /* checked with the other parameters when the law is evaluated */
        x->d.stale = 1;
        x->d.params_checked = 0;
    }
    return status;
}

int gr_get_string(GrInstance *x, const unsigned vr[], size_t n, const char *v[]) {
    int status = GR_OK;
    size_t k;
    if (!gr_allowed(x, "GetString", GET_MODES)) return GR_ERROR;
    for (k = 0; k < n; k++) {
        if (variable(x, vr[k], GR_STRING, "String") == NULL) { status = GR_ERROR; v[k] = ""; continue; }
        v[k] = x->d.law;
    }
    return status;
}

int gr_no_variables(GrInstance *x, const char *kind, const unsigned vr[], size_t n) {
    size_t k;
    for (k = 0; k < n; k++)
        gr_log(x, GR_ERROR, "logStatusError", "no %s variable with value reference %u", kind, vr[k]);
    return n == 0 ? GR_OK : GR_ERROR;
}

int gr_enter_initialization(GrInstance *x, double start_time) {
    if (!gr_allowed(x, "EnterInitializationMode", GR_INSTANTIATED)) return GR_ERROR;
    x->d.mode = GR_INITIALIZATION;
    x->d.time = start_time;
    x->d.stale = 1;
    return GR_OK;
}

int gr_exit_initialization(GrInstance *x) {
    int status;
    if (!gr_allowed(x, "ExitInitializationMode", GR_INITIALIZATION)) return GR_ERROR;
    status = refresh(x);
    x->d.mode = x->model_exchange ? GR_EVENT : GR_STEP;
    /* co-simulation: the error is logged and the next doStep is discarded */
    return status == GR_DISCARD ? GR_WARNING : status;
}

int gr_do_step(GrInstance *x, double current_point, double step) {
    int status;
    if (!gr_allowed(x, "DoStep", GR_STEP)) return GR_ERROR;
    if (!(step >= 0.0) || isinf(step)) {
        gr_log(x, GR_ERROR, "logStatusError", "communicationStepSize must be finite and >= 0, got %.17g",
               step);
        return GR_ERROR;
    }
    status = x->d.stale || !x->d.valid ? refresh(x) : GR_OK;
    if (status == GR_OK) x->d.time = current_point + step;
    return status;
}

int gr_terminate(GrInstance *x) {
    if (!gr_allowed(x, "Terminate", GR_STEP | GR_EVENT | GR_CONTINUOUS)) return GR_ERROR;
    x->d.mode = GR_TERMINATED;
    return GR_OK;
}

int gr_unsupported(GrInstance *x, const char *call) {
    gr_log(x, GR_ERROR, "logStatusError", "%s%s is not supported by this FMU", x->prefix, call);
    return GR_ERROR;
}

int gr_no_states(GrInstance *x, const char *call, size_t n, int modes) {
    if (!gr_allowed(x, call, modes)) return GR_ERROR;
    if (n != 0) {
        gr_log(x, GR_ERROR, "logStatusError", "%s%s: this FMU has no continuous states or event "
               "indicators, got a size of %lu", x->prefix, call, (unsigned long)n);
        return GR_ERROR;
    }
    return GR_OK;
}

/* -- FMU state: a copy of GrData ------------------------------------------------------------ */

static int gr_get_state_from_data(GrInstance *x, const GrData *data, void **state) {
    if (state == NULL) {
        gr_log(x, GR_ERROR, "logStatusError", "no pointer to store the FMU state in");
        return GR_ERROR;
    }
    if (*state == NULL) *state = malloc(sizeof(GrData)); /* else: overwrite the given state */
    if (*state == NULL) {
        gr_log(x, GR_ERROR, "logStatusError", "out of memory for an FMU state");
        return GR_ERROR;
    }
    memcpy(*state, data, sizeof *data);
    return GR_OK;
}

int gr_get_state(GrInstance *x, void **state) {
    return gr_get_state_from_data(x, &x->d, state);
}

static int state_ok(GrInstance *x, const GrData *s) {
    if (s != NULL && memcmp(s->token, GR_INSTANTIATION_TOKEN, sizeof s->token) == 0) return 1;
    gr_log(x, GR_ERROR, "logStatusError", "not a state of this FMU");
    return 0;
}

int gr_set_state(GrInstance *x, const void *state) {
    if (!state_ok(x, (const GrData *)state)) return GR_ERROR;
    memcpy(&x->d, state, sizeof x->d);
    return GR_OK;
}

int gr_free_state(GrInstance *x, void **state) {
    (void)x;
    if (state != NULL) { free(*state); *state = NULL; }
    return GR_OK;
}

size_t gr_state_size(void) {
    return sizeof(GrData);
}

int gr_serialize(GrInstance *x, const void *state, unsigned char *bytes, size_t size) {
    if (!state_ok(x, (const GrData *)state)) return GR_ERROR;
    if (size < sizeof(GrData)) {
        gr_log(x, GR_ERROR, "logStatusError", "serialized state needs %lu bytes, got %lu",
               (unsigned long)sizeof(GrData), (unsigned long)size);
        return GR_ERROR;
    }
    memcpy(bytes, state, sizeof(GrData));
    return GR_OK;
}

int gr_deserialize(GrInstance *x, const unsigned char *bytes, size_t size, void **state) {
    GrData data;
    if (bytes == NULL || size != sizeof(GrData)) {
        gr_log(x, GR_ERROR, "logStatusError", "not a serialized state of this FMU (%lu bytes, expected %lu)",
               (unsigned long)size, (unsigned long)sizeof(GrData));
        return GR_ERROR;
    }
    memcpy(&data, bytes, sizeof data);
    data.law[GR_LAW_TEXT - 1] = '\0';
    if (!state_ok(x, &data)) return GR_ERROR;
    return gr_get_state_from_data(x, &data, state);
}
