#include "config.h"
#include "model.h"

// The rotor of config.h: x = (q1, qd1), ẋ = (qd1, tau1 / J).

Status setStartValues(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    M(q1) = 0.3;
    M(qd1) = 0;
    M(tau1) = 0;
    M(J) = 0.225;

    comp->isDirtyValues = true;

    return OK;
}

Status calculateValues(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    M(der_qd1) = M(tau1) / M(J);

    comp->isDirtyValues = false;

    return OK;
}

Status getFloat64(ModelInstance* comp, ValueReference vr, double values[], size_t nValues, size_t* index) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(values);
    ASSERT_NOT_NULL2(index);

    calculateValues(comp);

    ASSERT_NVALUES(1);
    switch (vr) {
        case vr_time:    values[(*index)++] = comp->time; return OK;
        case vr_q1:      values[(*index)++] = M(q1); return OK;
        case vr_qd1:     values[(*index)++] = M(qd1); return OK;
        case vr_der_qd1: values[(*index)++] = M(der_qd1); return OK;
        case vr_tau1:    values[(*index)++] = M(tau1); return OK;
        case vr_J:       values[(*index)++] = M(J); return OK;
        default:
            logError(comp, "Get Float64 is not allowed for value reference %u.", vr);
            return Error;
    }
}

Status setFloat64(ModelInstance* comp, ValueReference vr, const double values[], size_t nValues, size_t* index) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(values);
    ASSERT_NOT_NULL2(index);

    ASSERT_NVALUES(1);
    switch (vr) {
        case vr_q1:   M(q1) = values[(*index)++]; break;
        case vr_qd1:  M(qd1) = values[(*index)++]; break;
        case vr_tau1: M(tau1) = values[(*index)++]; break;
        case vr_J:
            if (comp->state != Instantiated && comp->state != InitializationMode) {
                logError(comp, "Variable J can only be set after instantiation or in initialization mode.");
                return Error;
            }
            M(J) = values[(*index)++];
            break;
        default:
            logError(comp, "Set Float64 is not allowed for value reference %u.", vr);
            return Error;
    }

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

    x[0] = M(q1);
    x[1] = M(qd1);

    return OK;
}

Status getNominalsOfContinuousStates(ModelInstance* comp, double nominals[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(nominals);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    nominals[0] = 1.0;
    nominals[1] = 1.0;

    return OK;
}

Status setContinuousStates(ModelInstance *comp, const double x[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(x);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    M(q1) = x[0];
    M(qd1) = x[1];

    comp->isDirtyValues = true;

    return OK;
}

Status getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(dx);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    calculateValues(comp);

    dx[0] = M(qd1);
    dx[1] = M(der_qd1);

    return OK;
}

#ifdef ROTOR_EVENT_INDICATOR
size_t getNumberOfEventIndicators(ModelInstance* comp) {
    UNUSED(comp);
    return 1;
}

Status getEventIndicators(ModelInstance *comp, double z[], size_t nz) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_SIZE_T(nz, 1);
    z[0] = M(q1) - 0.25;
    return OK;
}
#endif

Status eventUpdate(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    comp->valuesOfContinuousStatesChanged   = false;
    comp->nominalsOfContinuousStatesChanged = false;
    comp->terminateSimulation               = false;
#ifdef ROTOR_TIME_EVENT
    comp->nextEventTimeDefined              = comp->time < 0.25037;
    comp->nextEventTime                     = 0.25037;
#else
    comp->nextEventTimeDefined              = false;
#endif

    return OK;
}
