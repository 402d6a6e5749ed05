#ifndef config_h
#define config_h

// A rotor: J q̈1 = tau1 (one link turning about the gravity axis, with no
// friction), built on the Reference FMUs' framework (../reference) with
// both interfaces. -DROTOR_EVENT_INDICATOR adds a state event (z = q1 − 0.25) and
// -DROTOR_TIME_EVENT a time event at t = 0.25037 s (off every grid), both
// without effect, for the tests of cosim's model-exchange events.
#define MODEL_IDENTIFIER rotor
#define INSTANTIATION_TOKEN "{6C1E3A52-2D7B-4F0E-9C1A-5B2E8D4F7A10}"

#define CO_SIMULATION
#define MODEL_EXCHANGE

#define MAX_CONTINUOUS_STATES 2
#ifdef ROTOR_EVENT_INDICATOR
#define MAX_EVENT_INDICATORS 1
#endif
#ifdef ROTOR_TIME_EVENT
#define EVENT_UPDATE
#endif

#define SET_FLOAT64

// The co-simulation interface's own explicit Euler step: the plant's substep.
#define FIXED_SOLVER_STEP 1e-4
#define DEFAULT_STOP_TIME 1

typedef enum {
    vr_time, vr_q1, vr_qd1, vr_der_qd1, vr_tau1, vr_J
} ValueReference;

typedef struct {

    double q1;
    double qd1;
    double der_qd1;
    double tau1;
    double J;

} ModelData;

#endif /* config_h */
