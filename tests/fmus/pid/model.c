#include "config.h"
#include "model.h"

// The PID law of config.h.

Status setStartValues(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    for (int j = 0; j < JOINTS; j++) {
        M(q)[j] = M(qd)[j] = M(q_ref)[j] = M(qd_ref)[j] = 0;
        M(z)[j] = M(w)[j] = 0;
    }
    M(kp) = 400;
    M(kd) = 40;
    M(ki) = 200;
    M(kf) = 30;
    M(tf) = 0.02;

    comp->isDirtyValues = true;

    return OK;
}

Status calculateValues(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    for (int j = 0; j < JOINTS; j++) {
        double e = M(q_ref)[j] - M(q)[j], ed = M(qd_ref)[j] - M(qd)[j];
        M(tau)[j] = M(kp) * e + M(kd) * ed + M(ki) * M(z)[j] + M(kf) * (e - M(w)[j]);
        M(der_z)[j] = e;
        M(der_w)[j] = (e - M(w)[j]) / M(tf);
    }

    comp->isDirtyValues = false;

    return OK;
}

/* The value of reference vr, or NULL. */
static double *variable(ModelInstance *comp, ValueReference vr) {
    double *group[] = {M(q), M(qd), M(q_ref), M(qd_ref), M(tau), M(z), M(w), M(der_z), M(der_w)};
    if (vr >= vr_q && vr < vr_kp) return &group[(vr - 1) / JOINTS][(vr - 1) % JOINTS];
    switch (vr) {
        case vr_kp: return &M(kp);
        case vr_kd: return &M(kd);
        case vr_ki: return &M(ki);
        case vr_kf: return &M(kf);
        case vr_tf: return &M(tf);
        default: return NULL;
    }
}

Status getFloat64(ModelInstance* comp, ValueReference vr, double values[], size_t nValues, size_t* index) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(values);
    ASSERT_NOT_NULL2(index);

    calculateValues(comp);

    ASSERT_NVALUES(1);
    if (vr == vr_time) {
        values[(*index)++] = comp->time;
        return OK;
    }
    double *x = variable(comp, vr);
    if (!x) {
        logError(comp, "Get Float64 is not allowed for value reference %u.", vr);
        return Error;
    }
    values[(*index)++] = *x;
    return OK;
}

Status setFloat64(ModelInstance* comp, ValueReference vr, const double values[], size_t nValues, size_t* index) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(values);
    ASSERT_NOT_NULL2(index);

    ASSERT_NVALUES(1);
    if (vr >= vr_kp && comp->state != Instantiated && comp->state != InitializationMode) {
        logError(comp, "The parameter with value reference %u can only be set after instantiation or in initialization mode.", vr);
        return Error;
    }
    if (vr < vr_q || (vr >= vr_tau && vr < vr_kp) || !variable(comp, vr)) {
        logError(comp, "Set Float64 is not allowed for value reference %u.", vr);
        return Error;
    }
    *variable(comp, vr) = values[(*index)++];

    comp->isDirtyValues = true;

    return OK;
}

size_t getNumberOfContinuousStates(ModelInstance* comp) {
    UNUSED(comp);
    return MAX_CONTINUOUS_STATES;
}

Status getContinuousStates(ModelInstance *comp, double x[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(x);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    for (int j = 0; j < JOINTS; j++) {
        x[j] = M(z)[j];
        x[JOINTS + j] = M(w)[j];
    }

    return OK;
}

Status getNominalsOfContinuousStates(ModelInstance* comp, double nominals[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(nominals);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    for (size_t k = 0; k < nx; k++) nominals[k] = 1.0;

    return OK;
}

Status setContinuousStates(ModelInstance *comp, const double x[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(x);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    for (int j = 0; j < JOINTS; j++) {
        M(z)[j] = x[j];
        M(w)[j] = x[JOINTS + j];
    }

    comp->isDirtyValues = true;

    return OK;
}

Status getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(dx);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    calculateValues(comp);

    for (int j = 0; j < JOINTS; j++) {
        dx[j] = M(der_z)[j];
        dx[JOINTS + j] = M(der_w)[j];
    }

    return OK;
}

Status eventUpdate(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    comp->valuesOfContinuousStatesChanged   = false;
    comp->nominalsOfContinuousStatesChanged = false;
    comp->terminateSimulation               = false;
    comp->nextEventTimeDefined              = false;

    return OK;
}
