#ifndef config_h
#define config_h

// A PID law for three joints with a filtered derivative of the error, as a
// continuous-time model: per joint j, with e = q_ref − q, ė = qd_ref − qd,
//   tau_j = kp e + kd ė + ki z_j + kf (e − w_j),
//   dz_j/dt = e,   dw_j/dt = (e − w_j) / tf.
// States x = (z1, z2, z3, w1, w2, w3). Built on the Reference FMUs'
// framework (../reference) with both interfaces, for the tests of a
// model-exchange FMU as the controller.
#define MODEL_IDENTIFIER pid
#define INSTANTIATION_TOKEN "{5C2E9A71-3D4B-4F08-A6C1-8E7B2D90F513}"

#define CO_SIMULATION
#define MODEL_EXCHANGE

#define JOINTS 3
#define MAX_CONTINUOUS_STATES 6

#define SET_FLOAT64

// The co-simulation interface's own explicit Euler step.
#define FIXED_SOLVER_STEP 1e-4
#define DEFAULT_STOP_TIME 1

// Value references: time 0; per joint (j = 0, 1, 2) q 1+j, qd 4+j,
// q_ref 7+j, qd_ref 10+j, tau 13+j, z 16+j, w 19+j, der(z) 22+j,
// der(w) 25+j; parameters kp 28, kd 29, ki 30, kf 31, tf 32.
typedef enum {
    vr_time = 0, vr_q = 1, vr_qd = 4, vr_q_ref = 7, vr_qd_ref = 10, vr_tau = 13, vr_z = 16, vr_w = 19,
    vr_der_z = 22, vr_der_w = 25, vr_kp = 28, vr_kd, vr_ki, vr_kf, vr_tf, vr_end
} ValueReference;

typedef struct {

    double q[JOINTS];
    double qd[JOINTS];
    double q_ref[JOINTS];
    double qd_ref[JOINTS];
    double tau[JOINTS];
    double z[JOINTS];
    double w[JOINTS];
    double der_z[JOINTS];
    double der_w[JOINTS];
    double kp;
    double kd;
    double ki;
    double kf;
    double tf;

} ModelData;

#endif /* config_h */
