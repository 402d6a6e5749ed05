/* The FMI 2.0 co-simulation face of a test FMU written against FMI 3.0
 * (tests/fmus/dcmotor, tests/fmus/pd), compiled beside it: each fmi2 call
 * is the fmi3 call of the same meaning on the same model. FMI 2.0 gives
 * the start time in fmi2SetupExperiment, before initialisation, so the
 * face keeps it with the instance. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

void *fmi3InstantiateCoSimulation(const char *, const char *, const char *, bool, bool, bool, bool, const uint32_t *, size_t,
                                  void *, void *, void *);
void fmi3FreeInstance(void *);
int fmi3EnterInitializationMode(void *, bool, double, double, bool, double);
int fmi3ExitInitializationMode(void *);
int fmi3Terminate(void *);
int fmi3SetFloat64(void *, const uint32_t[], size_t, const double[], size_t);
int fmi3GetFloat64(void *, const uint32_t[], size_t, double[], size_t);
int fmi3DoStep(void *, double, double, bool, bool *, bool *, bool *, double *);

typedef struct {
    void *model;
    double start;
} Face;

#define MODEL(f) (((Face *)(f))->model)

const char *fmi2GetVersion(void) { return "2.0"; }
const char *fmi2GetTypesPlatform(void) { return "default"; }

void *fmi2Instantiate(const char *name, int type, const char *guid, const char *resources, const void *callbacks, int visible,
                      int logging) {
    if (type != 1) return NULL; /* co-simulation only */
    Face *f = calloc(1, sizeof(Face));
    if (f) f->model = fmi3InstantiateCoSimulation(name, guid, resources, false, false, false, false, NULL, 0, NULL, NULL, NULL);
    return f;
}
void fmi2FreeInstance(void *f) {
    if (!f) return;
    fmi3FreeInstance(MODEL(f));
    free(f);
}
int fmi2SetupExperiment(void *f, int tolerance_defined, double tolerance, double start, int stop_defined, double stop) {
    ((Face *)f)->start = start;
    return 0;
}
int fmi2EnterInitializationMode(void *f) { return fmi3EnterInitializationMode(MODEL(f), false, 0.0, ((Face *)f)->start, false, 0.0); }
int fmi2ExitInitializationMode(void *f) { return fmi3ExitInitializationMode(MODEL(f)); }
int fmi2Terminate(void *f) { return fmi3Terminate(MODEL(f)); }
int fmi2SetReal(void *f, const unsigned int vr[], size_t n, const double v[]) { return fmi3SetFloat64(MODEL(f), vr, n, v, n); }
int fmi2GetReal(void *f, const unsigned int vr[], size_t n, double v[]) { return fmi3GetFloat64(MODEL(f), vr, n, v, n); }
int fmi2DoStep(void *f, double t, double h, int no_set_prior) {
    bool event, terminate, early;
    double last;
    return fmi3DoStep(MODEL(f), t, h, no_set_prior != 0, &event, &terminate, &early, &last);
}
