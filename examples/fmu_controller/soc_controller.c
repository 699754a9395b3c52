/*
 * A controller for edtsim written in C against the FMI 2.0 co-simulation API alone — no
 * edtsim code, no Python.  It shows that any FMU whose variables carry the controller's
 * declared names can take the place of edtsim's own controller:
 *
 *     edtsim run baseline --fmu controller=SocController.fmu
 *
 * The law (the same as examples/external_controller.py, the ROS 2 version): a generator with
 * an upper load-power limit that falls linearly from p_upper_max to p_upper_min as the
 * battery's state of charge rises from soc_knee to soc_full, so the battery is not
 * overcharged; no lower limit; a fixed nominal ion current.
 *
 * Inputs:      state_of_charge (1)
 * Outputs:     mode (Integer: 2 = limited generator), power_upper_cmd (W), power_lower_cmd (W),
 *              ion_current_cmd (A), ion_current_cap_cmd (A), setpoint_cmd, thrust_cap_cmd (N),
 *              load_resistance_cmd (ohm), protection_state (Integer: 1 while derated)
 * Parameters:  ion_current, ion_current_cap (A; the scenario's controller values are applied),
 *              p_upper_max, p_upper_min (W), soc_knee, soc_full (1) — this FMU's own
 *
 * Build: python examples/fmu_controller/build.py --out SocController.fmu  (see README.md).
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum {
    /* parameters */
    VR_ION_CURRENT, VR_ION_CURRENT_CAP, VR_P_UPPER_MAX, VR_P_UPPER_MIN, VR_SOC_KNEE, VR_SOC_FULL,
    /* input */
    VR_SOC,
    /* Real outputs */
    VR_SETPOINT, VR_UPPER, VR_LOWER, VR_ION_CMD, VR_ION_CAP_CMD, VR_THRUST_CAP, VR_LOAD_R,
    N_REAL,
    /* Integer outputs */
    VR_MODE = N_REAL, VR_PROTECTION,
    N_VARS
};

#define MODE_GENERATOR_LIMITED 2

typedef struct {
    double r[N_REAL];
    int mode, protection;
    fmi2CallbackFunctions cb;
    char name[128];
} Instance;

static void fail(Instance *c, const char *message) {
    if (c && c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", "%s", message);
}

/* the law: UL(soc) = p_upper_max above nothing, derated linearly between soc_knee and soc_full */
static void evaluate(Instance *c) {
    double *r = c->r, soc = r[VR_SOC], knee = r[VR_SOC_KNEE], full = r[VR_SOC_FULL];
    double f = soc <= knee ? 0.0 : soc >= full ? 1.0 : (soc - knee) / (full - knee);
    r[VR_UPPER] = r[VR_P_UPPER_MAX] - f * (r[VR_P_UPPER_MAX] - r[VR_P_UPPER_MIN]);
    r[VR_LOWER] = 0.0;
    r[VR_SETPOINT] = r[VR_THRUST_CAP] = r[VR_LOAD_R] = 0.0;
    r[VR_ION_CMD] = r[VR_ION_CURRENT];
    r[VR_ION_CAP_CMD] = r[VR_ION_CURRENT_CAP];
    c->mode = MODE_GENERATOR_LIMITED;
    c->protection = f > 0.0 ? 1 : 0;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || strcmp(guid, "{6f1c3c8e-2b1a-4f5e-9d3a-5c0c0a7e11e1}") != 0) return NULL;
    Instance *c = (Instance *)calloc(1, sizeof *c);
    if (!c) return NULL;
    c->cb = *cb;
    strncpy(c->name, name ? name : "", sizeof c->name - 1);
    c->r[VR_ION_CURRENT] = 1.0;
    c->r[VR_ION_CURRENT_CAP] = 2.0;
    c->r[VR_P_UPPER_MAX] = 20.0e3;
    c->r[VR_P_UPPER_MIN] = 2.0e3;
    c->r[VR_SOC_KNEE] = 0.8;
    c->r[VR_SOC_FULL] = 1.0;
    c->r[VR_SOC] = 0.5;
    evaluate(c);
    return c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1) {
    (void)c; (void)td; (void)tol; (void)t0; (void)sd; (void)t1;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *s = (Instance *)c;
    double *r = s->r;
    if (!(r[VR_P_UPPER_MIN] >= 0.0 && r[VR_P_UPPER_MIN] <= r[VR_P_UPPER_MAX] && r[VR_SOC_KNEE] >= 0.0 &&
          r[VR_SOC_KNEE] < r[VR_SOC_FULL] && r[VR_SOC_FULL] <= 1.0)) {
        fail(s, "need 0 <= p_upper_min <= p_upper_max and 0 <= soc_knee < soc_full <= 1");
        return fmi2Error;
    }
    evaluate(s);
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *s = (Instance *)c;
    for (size_t i = 0; i < n; ++i) {
        if (vr[i] >= N_REAL) return fail(s, "not a Real variable"), fmi2Error;
        v[i] = s->r[vr[i]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *s = (Instance *)c;
    for (size_t i = 0; i < n; ++i) {
        if (vr[i] > VR_SOC) return fail(s, "only parameters and the input can be set"), fmi2Error;
        s->r[vr[i]] = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Instance *s = (Instance *)c;
    for (size_t i = 0; i < n; ++i) {
        if (vr[i] == VR_MODE) v[i] = s->mode;
        else if (vr[i] == VR_PROTECTION) v[i] = s->protection;
        else return fail(s, "not an Integer variable"), fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : (fail((Instance *)c, "no Integer variable can be set"), fmi2Error);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : (fail((Instance *)c, "no Boolean variable"), fmi2Error);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : (fail((Instance *)c, "no Boolean variable"), fmi2Error);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : (fail((Instance *)c, "no String variable"), fmi2Error);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : (fail((Instance *)c, "no String variable"), fmi2Error);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_rollback) {
    (void)t; (void)h; (void)no_rollback;
    evaluate((Instance *)c); /* algebraic: the outputs at the end of the step from the inputs held */
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

/* what this FMU does not offer (canGetAndSetFMUstate="false" etc. in its model description) */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)c; (void)s; (void)n; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)c; (void)s; (void)b; (void)n; return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)c; (void)b; (void)n; (void)s; return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference k[],
                                        size_t nk, const fmi2Real dk[], fmi2Real du[]) {
    (void)c; (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
    return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Error; }
