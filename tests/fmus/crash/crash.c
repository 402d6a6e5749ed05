/* A three-joint plant FMU (FMI 3.0 co-simulation) that holds still, then
 * crashes inside fmi3DoStep once its time reaches 0.5 s: tests/fmu.rs runs
 * it as [plant.fmu] to show that the graph names the plant's process when
 * an FMU crashes in it. Only the functions cosim's host calls. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct { double t, tau[3], q[3], qd[3]; } Plant;

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible, bool logging,
                                  bool event_mode, bool early_return, const uint32_t *required, size_t n_required,
                                  void *env, void *log, void *intermediate) {
    Plant *p = calloc(1, sizeof(Plant));
    p->q[0] = 0.3310906671958971; p->q[1] = 1.2197955470358843; p->q[2] = -1.0605780291405986;
    return p;
}
void fmi3FreeInstance(void *p) { free(p); }
int fmi3EnterInitializationMode(void *p, bool td, double tol, double start, bool sd, double stop) { return 0; }
int fmi3ExitInitializationMode(void *p) { return 0; }
int fmi3Terminate(void *p) { return 0; }

static double *variable(Plant *p, uint32_t vr) {
    if (vr >= 1 && vr <= 3) return &p->tau[vr - 1];
    if (vr >= 1001 && vr <= 1003) return &p->q[vr - 1001];
    if (vr >= 2001 && vr <= 2003) return &p->qd[vr - 2001];
    return NULL;
}
int fmi3SetFloat64(void *i, const uint32_t vr[], size_t n, const double v[], size_t nv) {
    for (size_t k = 0; k < n; k++) { double *x = variable(i, vr[k]); if (!x) return 3; *x = v[k]; }
    return 0;
}
int fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    Plant *p = i;
    for (size_t k = 0; k < n; k++) { double *x = vr[k] == 0 ? &p->t : variable(p, vr[k]); if (!x) return 3; v[k] = *x; }
    return 0;
}
int fmi3DoStep(void *i, double t, double h, bool no_set, bool *event, bool *terminate, bool *early, double *last) {
    Plant *p = i;
    if (t >= 0.5) *(volatile int *)0 = 1; /* the crash */
    p->t = t + h;
    *event = false; *terminate = false; *early = false; *last = p->t;
    return 0;
}
