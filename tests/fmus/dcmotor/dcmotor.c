/* The drive of three joints as an FMI 3.0 co-simulation FMU: per joint a
 * DC motor seen as its q axis, a PI current loop on the torque command and
 * a DC-bus voltage limit with anti-windup, the model of cosim's built-in
 * [drive] (docs/drive.md), written here on its own so that tests/fmu.rs can
 * check the built-in drive against it. Per joint, with n the gear ratio:
 *   L di/dt = u - R i - ke n qd,     i* = tau_cmd / (n eta kt),
 *   u = kp (i* - i_m) + ki z,        dz/dt = i* - i_m,
 *   i_m = i + bias rounded to the sensor's resolution (held over a step),
 *   |u| <= V_bus bus_factor, z held while the loop asks for more,
 *   tau = n eta kt i.
 * Within one fmi3DoStep the inputs are held and the loop is linear: the
 * step is exact, by the closed-form exponential of the 2x2 system (not the
 * matrix-exponential routine cosim uses). The saturation is decided at the
 * start of the step. fmi3DoStep fails (fmi3Error) from the time fail_after
 * on, for the tests of a failing drive. The rest of the FMI 3.0 API is
 * there for masters that bind all of it (FMPy) and returns fmi3Error. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#define JOINTS 3
enum { R, L, KT, KE, GEAR, EFFICIENCY, BUS, KP, KI, RESOLUTION, FAIL_AFTER, PARAMETERS };

typedef struct {
    double t;
    double p[PARAMETERS];
    double tau_cmd[JOINTS], qd[JOINTS], bias[JOINTS], bus_factor[JOINTS];
    double i[JOINTS], z[JOINTS], reference[JOINTS];
    /* The last transition (a, b, h, Phi, Psi): the joints share it, and it
     * changes only with the step or the parameters (as cosim's drive keeps it). */
    double key[3], phi[2][2], psi[2][2];
} Drive;

static const double defaults[PARAMETERS] = {1.2, 2.0e-3, 0.2, 0.2, 100.0, 0.9, 48.0, 12.566370614359172, 7539.822368615503, 0.0, INFINITY};

const char *fmi3GetVersion(void) { return "3.0"; }
int fmi3SetDebugLogging(void *d, bool on, size_t n, const char *const categories[]) { return 0; }

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible, bool logging,
                                  bool event_mode, bool early_return, const uint32_t *required, size_t n_required,
                                  void *env, void *log, void *intermediate) {
    Drive *d = calloc(1, sizeof(Drive));
    for (int k = 0; k < PARAMETERS; k++) d->p[k] = defaults[k];
    for (int j = 0; j < JOINTS; j++) d->bus_factor[j] = 1.0;
    d->key[2] = NAN;
    return d;
}
void fmi3FreeInstance(void *d) { free(d); }
int fmi3EnterInitializationMode(void *d, bool td, double tol, double start, bool sd, double stop) {
    ((Drive *)d)->t = start;
    return 0;
}
int fmi3ExitInitializationMode(void *d) { return 0; }
int fmi3Terminate(void *d) { return 0; }

static double measured(const Drive *d, int j) {
    double res = d->p[RESOLUTION], seen = d->i[j] + d->bias[j];
    return res > 0.0 ? round(seen / res) * res : seen;
}
static double bus(const Drive *d, int j) { return d->p[BUS] * d->bus_factor[j]; }
static double torque(const Drive *d, int j) { return d->p[GEAR] * d->p[EFFICIENCY] * d->p[KT] * d->i[j]; }
static double voltage(const Drive *d, int j) {
    double u = d->p[KP] * (d->reference[j] - measured(d, j)) + d->p[KI] * d->z[j];
    return fmin(fmax(u, -bus(d, j)), bus(d, j));
}

/* Inputs 1-3 tau_cmd, 11-13 qd, 21-23 current_bias, 31-33 bus_factor;
 * outputs 101-103 tau, 111-113 i, 121-123 u; parameters 201-211. */
static double *input(Drive *d, uint32_t vr) {
    if (vr >= 1 && vr <= JOINTS) return &d->tau_cmd[vr - 1];
    if (vr >= 11 && vr < 11 + JOINTS) return &d->qd[vr - 11];
    if (vr >= 21 && vr < 21 + JOINTS) return &d->bias[vr - 21];
    if (vr >= 31 && vr < 31 + JOINTS) return &d->bus_factor[vr - 31];
    if (vr >= 201 && vr < 201 + PARAMETERS) return &d->p[vr - 201];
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
    Drive *d = i;
    for (size_t k = 0; k < n; k++) {
        uint32_t r = vr[k];
        double *x = input(d, r);
        if (r == 0) v[k] = d->t;
        else if (x) v[k] = *x;
        else if (r >= 101 && r < 101 + JOINTS) v[k] = torque(d, r - 101);
        else if (r >= 111 && r < 111 + JOINTS) v[k] = d->i[r - 111];
        else if (r >= 121 && r < 121 + JOINTS) v[k] = voltage(d, r - 121);
        else return 3;
    }
    return 0;
}

/* expm1(l h) / l, and h at l = 0. */
static double phi1(double l, double h) { return l == 0.0 ? h : expm1(l * h) / l; }

/* x(h) = Phi x + Psi c for dx/dt = A x + c, A = [[a, b], [-1, 0]]. */
static void transition(double a, double b, double h, double phi[2][2], double psi[2][2]) {
    const double A[2][2] = {{a, b}, {-1.0, 0.0}};
    double disc = a * a - 4.0 * b;
    if (disc > 0.0) {
        double s = sqrt(disc), l2 = 0.5 * (a - s), l1 = l2 != 0.0 ? b / l2 : 0.5 * (a + s);
        double e1 = exp(l1 * h), e2 = exp(l2 * h), f1 = phi1(l1, h), f2 = phi1(l2, h), w = 1.0 / (l1 - l2);
        for (int r = 0; r < 2; r++)
            for (int c = 0; c < 2; c++) {
                double eye = r == c, m2 = A[r][c] - l2 * eye, m1 = A[r][c] - l1 * eye;
                phi[r][c] = (e1 * m2 - e2 * m1) * w;
                psi[r][c] = (f1 * m2 - f2 * m1) * w;
            }
        return;
    }
    /* Complex or repeated roots: Phi by its formula, Psi = A^-1 (Phi - I) (b > 0 here). */
    double al = 0.5 * a, be = 0.5 * sqrt(-disc), e = exp(al * h);
    double cs = be > 0.0 ? cos(be * h) : 1.0, sn = be > 0.0 ? sin(be * h) / be : h;
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 2; c++) phi[r][c] = e * (cs * (r == c) + sn * (A[r][c] - al * (r == c)));
    const double inv[2][2] = {{0.0, -1.0}, {1.0 / b, a / b}};
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 2; c++) psi[r][c] = inv[r][0] * (phi[0][c] - (c == 0)) + inv[r][1] * (phi[1][c] - (c == 1));
}

int fmi3DoStep(void *i, double t, double h, bool no_set, bool *event, bool *terminate, bool *early, double *last) {
    Drive *d = i;
    const double *p = d->p;
    if (t >= p[FAIL_AFTER]) return 3;
    for (int j = 0; j < JOINTS; j++) {
        d->reference[j] = d->tau_cmd[j] / (p[GEAR] * p[EFFICIENCY] * p[KT]);
        double emf = p[KE] * (p[GEAR] * d->qd[j]);
        double target = d->reference[j] - (measured(d, j) - d->i[j]);
        double u = p[KP] * (target - d->i[j]) + p[KI] * d->z[j];
        if (fabs(u) > bus(d, j)) {
            double steady = (copysign(1.0, u) * bus(d, j) - emf) / p[R];
            d->i[j] = steady + (d->i[j] - steady) * exp(-h * p[R] / p[L]);
            continue;
        }
        double a = -(p[KP] + p[R]) / p[L], b = p[KI] / p[L];
        if (!(d->key[0] == a && d->key[1] == b && d->key[2] == h)) {
            transition(a, b, h, d->phi, d->psi);
            d->key[0] = a, d->key[1] = b, d->key[2] = h;
        }
        const double(*phi)[2] = d->phi, (*psi)[2] = d->psi;
        double c0 = (p[KP] * target - emf) / p[L], c1 = target, x0 = d->i[j], x1 = d->z[j];
        d->i[j] = (phi[0][0] * x0 + phi[0][1] * x1) + (psi[0][0] * c0 + psi[0][1] * c1);
        d->z[j] = (phi[1][0] * x0 + phi[1][1] * x1) + (psi[1][0] * c0 + psi[1][1] * c1);
    }
    d->t = t + h;
    *event = false;
    *terminate = false;
    *early = false;
    *last = d->t;
    return 0;
}

/* The rest of the API: not supported. */
#define UNSUPPORTED(name) \
    int name(void) { return 3; }
UNSUPPORTED(fmi3ActivateModelPartition)
UNSUPPORTED(fmi3CompletedIntegratorStep)
UNSUPPORTED(fmi3DeserializeFMUState)
UNSUPPORTED(fmi3EnterConfigurationMode)
UNSUPPORTED(fmi3EnterContinuousTimeMode)
UNSUPPORTED(fmi3EnterEventMode)
UNSUPPORTED(fmi3EnterStepMode)
UNSUPPORTED(fmi3EvaluateDiscreteStates)
UNSUPPORTED(fmi3ExitConfigurationMode)
UNSUPPORTED(fmi3FreeFMUState)
UNSUPPORTED(fmi3GetAdjointDerivative)
UNSUPPORTED(fmi3GetBinary)
UNSUPPORTED(fmi3GetBoolean)
UNSUPPORTED(fmi3GetClock)
UNSUPPORTED(fmi3GetContinuousStateDerivatives)
UNSUPPORTED(fmi3GetContinuousStates)
UNSUPPORTED(fmi3GetDirectionalDerivative)
UNSUPPORTED(fmi3GetEventIndicators)
UNSUPPORTED(fmi3GetFMUState)
UNSUPPORTED(fmi3GetFloat32)
UNSUPPORTED(fmi3GetInt16)
UNSUPPORTED(fmi3GetInt32)
UNSUPPORTED(fmi3GetInt64)
UNSUPPORTED(fmi3GetInt8)
UNSUPPORTED(fmi3GetIntervalDecimal)
UNSUPPORTED(fmi3GetIntervalFraction)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates)
UNSUPPORTED(fmi3GetNumberOfContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators)
UNSUPPORTED(fmi3GetNumberOfVariableDependencies)
UNSUPPORTED(fmi3GetOutputDerivatives)
UNSUPPORTED(fmi3GetShiftDecimal)
UNSUPPORTED(fmi3GetShiftFraction)
UNSUPPORTED(fmi3GetString)
UNSUPPORTED(fmi3GetUInt16)
UNSUPPORTED(fmi3GetUInt32)
UNSUPPORTED(fmi3GetUInt64)
UNSUPPORTED(fmi3GetUInt8)
UNSUPPORTED(fmi3GetVariableDependencies)
UNSUPPORTED(fmi3Reset)
UNSUPPORTED(fmi3SerializeFMUState)
UNSUPPORTED(fmi3SerializedFMUStateSize)
UNSUPPORTED(fmi3SetBinary)
UNSUPPORTED(fmi3SetBoolean)
UNSUPPORTED(fmi3SetClock)
UNSUPPORTED(fmi3SetContinuousStates)
UNSUPPORTED(fmi3SetFMUState)
UNSUPPORTED(fmi3SetFloat32)
UNSUPPORTED(fmi3SetInt16)
UNSUPPORTED(fmi3SetInt32)
UNSUPPORTED(fmi3SetInt64)
UNSUPPORTED(fmi3SetInt8)
UNSUPPORTED(fmi3SetIntervalDecimal)
UNSUPPORTED(fmi3SetIntervalFraction)
UNSUPPORTED(fmi3SetShiftDecimal)
UNSUPPORTED(fmi3SetShiftFraction)
UNSUPPORTED(fmi3SetString)
UNSUPPORTED(fmi3SetTime)
UNSUPPORTED(fmi3SetUInt16)
UNSUPPORTED(fmi3SetUInt32)
UNSUPPORTED(fmi3SetUInt64)
UNSUPPORTED(fmi3SetUInt8)
UNSUPPORTED(fmi3UpdateDiscreteStates)
void *fmi3InstantiateModelExchange(void) { return NULL; }
void *fmi3InstantiateScheduledExecution(void) { return NULL; }
