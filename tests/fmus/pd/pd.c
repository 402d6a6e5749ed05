/* A PD law for three joints as an FMI 3.0 co-simulation FMU, written apart
 * from cosim's own `pd` (controller/src/baseline.rs) so that
 * tests/fmu_controller.rs can run it as [controller] kind = "fmu" against
 * it. With e = q - q_ref and ed = qd - qd_ref per joint:
 *   tau = -kp e - kd ed,   s = ed + e,
 * outputs of the inputs set last (direct feedthrough); fmi3DoStep only
 * advances the clock, and fails (fmi3Error) from the time fail_after on.
 * Only the functions cosim's host calls. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#define JOINTS 3

typedef struct {
    double t, kp, kd, fail_after;
    double q[JOINTS], qd[JOINTS], q_ref[JOINTS], qd_ref[JOINTS];
} Pd;

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible, bool logging,
                                  bool event_mode, bool early_return, const uint32_t *required, size_t n_required,
                                  void *env, void *log, void *intermediate) {
    Pd *p = calloc(1, sizeof(Pd));
    p->kp = 100.0;
    p->kd = 20.0;
    p->fail_after = INFINITY;
    return p;
}
void fmi3FreeInstance(void *p) { free(p); }
int fmi3EnterInitializationMode(void *p, bool td, double tol, double start, bool sd, double stop) {
    ((Pd *)p)->t = start;
    return 0;
}
int fmi3ExitInitializationMode(void *p) { return 0; }
int fmi3Terminate(void *p) { return 0; }

/* Inputs 1-3 q, 11-13 qd, 21-23 q_ref, 31-33 qd_ref; parameters 201 kp,
 * 202 kd, 203 fail_after; outputs 101-103 tau, 111-113 s. */
static double *input(Pd *p, uint32_t vr) {
    if (vr >= 1 && vr <= JOINTS) return &p->q[vr - 1];
    if (vr >= 11 && vr < 11 + JOINTS) return &p->qd[vr - 11];
    if (vr >= 21 && vr < 21 + JOINTS) return &p->q_ref[vr - 21];
    if (vr >= 31 && vr < 31 + JOINTS) return &p->qd_ref[vr - 31];
    if (vr == 201) return &p->kp;
    if (vr == 202) return &p->kd;
    if (vr == 203) return &p->fail_after;
    return NULL;
}
int fmi3SetFloat64(void *i, const uint32_t vr[], size_t n, const double v[], size_t nv) {
    for (size_t k = 0; k < n; k++) {
        double *x = input(i, vr[k]);
        if (!x) return 3;
        *x = v[k];
    }
    return 0;
}
int fmi3GetFloat64(void *i, const uint32_t vr[], size_t n, double v[], size_t nv) {
    Pd *p = i;
    for (size_t k = 0; k < n; k++) {
        uint32_t r = vr[k];
        double *x = input(p, r);
        if (r == 0) v[k] = p->t;
        else if (x) v[k] = *x;
        else if (r >= 101 && r < 101 + JOINTS) {
            int j = r - 101;
            double e = p->q[j] - p->q_ref[j], ed = p->qd[j] - p->qd_ref[j];
            v[k] = -(p->kp * e) - p->kd * ed;
        } else if (r >= 111 && r < 111 + JOINTS) {
            int j = r - 111;
            v[k] = (p->qd[j] - p->qd_ref[j]) + (p->q[j] - p->q_ref[j]);
        } else return 3;
    }
    return 0;
}
int fmi3DoStep(void *i, double t, double h, bool no_set, bool *event, bool *terminate, bool *early, double *last) {
    Pd *p = i;
    if (t >= p->fail_after) return 3;
    p->t = t + h;
    *event = false;
    *terminate = false;
    *early = false;
    *last = p->t;
    return 0;
}
