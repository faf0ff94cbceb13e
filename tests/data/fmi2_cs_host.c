/* A native FMI 2.0 co-simulation host for tests/test_fmu_process.py: no Python in it (the FMU's
 * wrapper brings the interpreter, as documentation/index.html of the FMU explains). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void *stepFinished;
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *message, ...) {
    (void)env; (void)category;
    va_list args; va_start(args, message);
    fprintf(stderr, "[%s status %d] ", name, status); vfprintf(stderr, message, args); fputc('\n', stderr);
    va_end(args);
}

#define LOAD(name) name##_t name = (name##_t)dlsym(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 3; }
typedef fmi2Component (*fmi2Instantiate_t)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*fmi2SetupExperiment_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*fmi2EnterInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2SetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*fmi2GetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*fmi2DoStep_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*fmi2Terminate_t)(fmi2Component);
typedef void (*fmi2FreeInstance_t)(fmi2Component);

/* usage: host <unzipped FMU dir> <guid> <steps> <shear rate> <pressure> [exit-early]
 * exit-early: exit without fmi2FreeInstance and dlclose, as a host that gives up does. */
int main(int argc, char **argv) {
    if (argc != 6 && argc != 7) return 2;
    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/GranularRheology.so", argv[1]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", 1, argv[2], uri, &cb, 0, 1);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    long steps = atol(argv[3]);
    const fmi2ValueReference in[2] = {0, 1}, out[1] = {12};
    fmi2Real values[2] = {atof(argv[4]), atof(argv[5])}, mu = -1.0;
    int status = fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) | fmi2EnterInitializationMode(c)
                 | fmi2ExitInitializationMode(c);
    for (long i = 0; i < steps && status == 0; i++) {
        status |= fmi2SetReal(c, in, 2, values);
        status |= fmi2DoStep(c, 0.01 * i, 0.01, 1);
        status |= fmi2GetReal(c, out, 1, &mu);
    }
    printf("status %d mu %.17g\n", status, mu);
    fflush(stdout);
    if (argc == 7) exit(status == 0 ? 0 : 5);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    dlclose(lib);
    return status == 0 ? 0 : 5;
}
