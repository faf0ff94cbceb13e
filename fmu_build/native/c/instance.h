/* One instance of the law's FMU, independent of the FMI version: values by value reference, the
 * life-cycle mode, the evaluation of the law and the FMU state. fmi2.c and fmi3.c map the FMI 2.0
 * and FMI 3.0 calls onto these functions. */
#ifndef GR_INSTANCE_H
#define GR_INSTANCE_H

#include <stddef.h>

#include "config.h"
#include "model.h"

/* Status codes: the same numbers as fmi2Status and fmi3Status. */
enum { GR_OK = 0, GR_WARNING = 1, GR_DISCARD = 2, GR_ERROR = 3, GR_FATAL = 4 };

/* Life-cycle modes, as bits so that a call can name the modes it is allowed in. */
enum {
    GR_INSTANTIATED = 1, GR_INITIALIZATION = 2, GR_STEP = 4, GR_EVENT = 8,
    GR_CONTINUOUS = 16, GR_TERMINATED = 32
};
#define GR_ANY_MODE 63
#define GR_LAW_TEXT 64
#define GR_NAME_SIZE 128
#define GR_MESSAGE_SIZE 512

/* What an FMU state holds: everything but the host's callbacks. */
typedef struct {
    char token[sizeof(GR_INSTANTIATION_TOKEN)];
    int mode, stale, valid;
    int params_checked; /* the current parameters were found valid (reset when one is set) */
    double time;
    double real[GR_N_VARIABLES];
    int regime;
    char law[GR_LAW_TEXT];
} GrData;

typedef struct GrInstance GrInstance;
typedef void GrLogger(GrInstance *instance, int status, const char *category, const char *message);

struct GrInstance {
    GrData d;
    int model_exchange;
    int logging_on;
    const char *prefix; /* "fmi2" or "fmi3": names the calls in messages */
    char name[GR_NAME_SIZE];
    GrLogger *log;
};

void gr_init(GrInstance *x, const char *name, int model_exchange, int logging_on, const char *prefix,
             GrLogger *log);
void gr_reset(GrInstance *x);
void gr_log(GrInstance *x, int status, const char *category, const char *format, ...);
int gr_allowed(GrInstance *x, const char *call, int modes);

int gr_set_real(GrInstance *x, const unsigned vr[], size_t n, const double v[]);
int gr_get_real(GrInstance *x, const unsigned vr[], size_t n, double v[]);
int gr_set_integer(GrInstance *x, const unsigned vr[], size_t n, const int v[]);
int gr_get_integer(GrInstance *x, const unsigned vr[], size_t n, int v[]);
int gr_set_string(GrInstance *x, const unsigned vr[], size_t n, const char *const v[]);
int gr_get_string(GrInstance *x, const unsigned vr[], size_t n, const char *v[]);
int gr_no_variables(GrInstance *x, const char *kind, const unsigned vr[], size_t n);

int gr_enter_initialization(GrInstance *x, double start_time);
int gr_exit_initialization(GrInstance *x);
int gr_do_step(GrInstance *x, double current, double step);
int gr_terminate(GrInstance *x);
int gr_unsupported(GrInstance *x, const char *call);
int gr_no_states(GrInstance *x, const char *call, size_t n, int modes);

int gr_get_state(GrInstance *x, void **state);
int gr_set_state(GrInstance *x, const void *state);
int gr_free_state(GrInstance *x, void **state);
size_t gr_state_size(void);
int gr_serialize(GrInstance *x, const void *state, unsigned char *bytes, size_t size);
int gr_deserialize(GrInstance *x, const unsigned char *bytes, size_t size, void **state);

#endif
