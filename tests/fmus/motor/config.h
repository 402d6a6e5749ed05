#ifndef config_h
#define config_h

// One joint's DC motor and PI current loop as a continuous-time model
// (docs/drive.md, without the current sensor): states x = (i1, z1),
//   L di1/dt = u1 − R i1 − ke gear qd1,
//   dz1/dt   = i* − i1 (held while the bus limits u1),
//   u1 = clamp(kp (i* − i1) + ki z1, ±bus), i* = tau_cmd1 / (gear efficiency kt),
//   tau1 = gear efficiency kt i1.
// Built on the Reference FMUs' framework (../reference) with both
// interfaces, for the tests of a model-exchange FMU as [drive.fmu].
#define MODEL_IDENTIFIER motor
#define INSTANTIATION_TOKEN "{0B7D3F4E-8A21-4C6B-9E55-2F1A7C3D9B84}"

#define CO_SIMULATION
#define MODEL_EXCHANGE

#define MAX_CONTINUOUS_STATES 2

#define SET_FLOAT64

// The co-simulation interface's own explicit Euler step: the drive's step.
#define FIXED_SOLVER_STEP 5e-5
#define DEFAULT_STOP_TIME 1

typedef enum {
    vr_time, vr_i1, vr_z1, vr_der_i1, vr_der_z1, vr_tau_cmd1, vr_qd1, vr_tau1, vr_u1,
    vr_R, vr_L, vr_kt, vr_ke, vr_gear, vr_efficiency, vr_bus, vr_kp, vr_ki
} ValueReference;

typedef struct {

    double i1;
    double z1;
    double der_i1;
    double der_z1;
    double tau_cmd1;
    double qd1;
    double tau1;
    double u1;
    double R;
    double L;
    double kt;
    double ke;
    double gear;
    double efficiency;
    double bus;
    double kp;
    double ki;

} ModelData;

#endif /* config_h */
