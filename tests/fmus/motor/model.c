#include "config.h"
#include "model.h"

// The motor of config.h.

Status setStartValues(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    M(i1) = 0;
    M(z1) = 0;
    M(tau_cmd1) = 0;
    M(qd1) = 0;
    M(R) = 1.2;
    M(L) = 2e-3;
    M(kt) = 0.2;
    M(ke) = 0.2;
    M(gear) = 100;
    M(efficiency) = 0.9;
    M(bus) = 48;
    M(kp) = 12.566370614359172;
    M(ki) = 7539.822368615503;

    comp->isDirtyValues = true;

    return OK;
}

Status calculateValues(ModelInstance *comp) {
    ASSERT_NOT_NULL2(comp);

    double k = M(gear) * M(efficiency) * M(kt);
    double e = M(tau_cmd1) / k - M(i1);
    double u = M(kp) * e + M(ki) * M(z1);
    M(der_z1) = e;
    if (u > M(bus)) {
        u = M(bus);
        M(der_z1) = 0;
    } else if (u < -M(bus)) {
        u = -M(bus);
        M(der_z1) = 0;
    }
    M(u1) = u;
    M(der_i1) = (u - M(R) * M(i1) - M(ke) * M(gear) * M(qd1)) / M(L);
    M(tau1) = k * M(i1);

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
        case vr_time:       values[(*index)++] = comp->time; return OK;
        case vr_i1:         values[(*index)++] = M(i1); return OK;
        case vr_z1:         values[(*index)++] = M(z1); return OK;
        case vr_der_i1:     values[(*index)++] = M(der_i1); return OK;
        case vr_der_z1:     values[(*index)++] = M(der_z1); return OK;
        case vr_tau_cmd1:   values[(*index)++] = M(tau_cmd1); return OK;
        case vr_qd1:        values[(*index)++] = M(qd1); return OK;
        case vr_tau1:       values[(*index)++] = M(tau1); return OK;
        case vr_u1:         values[(*index)++] = M(u1); return OK;
        case vr_R:          values[(*index)++] = M(R); return OK;
        case vr_L:          values[(*index)++] = M(L); return OK;
        case vr_kt:         values[(*index)++] = M(kt); return OK;
        case vr_ke:         values[(*index)++] = M(ke); return OK;
        case vr_gear:       values[(*index)++] = M(gear); return OK;
        case vr_efficiency: values[(*index)++] = M(efficiency); return OK;
        case vr_bus:        values[(*index)++] = M(bus); return OK;
        case vr_kp:         values[(*index)++] = M(kp); return OK;
        case vr_ki:         values[(*index)++] = M(ki); return OK;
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
    if (vr >= vr_R && comp->state != Instantiated && comp->state != InitializationMode) {
        logError(comp, "The parameter with value reference %u can only be set after instantiation or in initialization mode.", vr);
        return Error;
    }
    switch (vr) {
        case vr_tau_cmd1:   M(tau_cmd1) = values[(*index)++]; break;
        case vr_qd1:        M(qd1) = values[(*index)++]; break;
        case vr_R:          M(R) = values[(*index)++]; break;
        case vr_L:          M(L) = values[(*index)++]; break;
        case vr_kt:         M(kt) = values[(*index)++]; break;
        case vr_ke:         M(ke) = values[(*index)++]; break;
        case vr_gear:       M(gear) = values[(*index)++]; break;
        case vr_efficiency: M(efficiency) = values[(*index)++]; break;
        case vr_bus:        M(bus) = values[(*index)++]; break;
        case vr_kp:         M(kp) = values[(*index)++]; break;
        case vr_ki:         M(ki) = values[(*index)++]; break;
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

    x[0] = M(i1);
    x[1] = M(z1);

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

    M(i1) = x[0];
    M(z1) = x[1];

    comp->isDirtyValues = true;

    return OK;
}

Status getDerivatives(ModelInstance *comp, double dx[], size_t nx) {
    ASSERT_NOT_NULL2(comp);
    ASSERT_NOT_NULL2(dx);
    ASSERT_SIZE_T(nx, MAX_CONTINUOUS_STATES);

    calculateValues(comp);

    dx[0] = M(der_i1);
    dx[1] = M(der_z1);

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
