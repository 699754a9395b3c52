/*
 * A minimal FMI 2.0 co-simulation host in plain C, with no Python of its own.
 *
 * It does what any FMI importer (fmusim, OMSimulator, Simulink's FMU block) does with a
 * co-simulation FMU: dlopen the binary, look up the fmi2 functions, instantiate, set up the
 * experiment, initialise, step with a fixed communication step, read the Real outputs after
 * every step, terminate, free the instance and dlclose the binary — then exit(0).
 *
 *   host BINARY.so GUID RESOURCE_URI START STOP STEP VR[,VR...] OUT.csv
 *
 * BINARY.so     the FMU's binaries/linux64/<modelIdentifier>.so (the FMU unzipped)
 * GUID          the modelDescription's guid
 * RESOURCE_URI  file:///.../resources
 * VR,...        value references of the Real variables to write to OUT.csv each step
 *
 * Every fmi2 status other than fmi2OK/fmi2Warning ends the host with exit code 3, after
 * printing which call failed; the FMU's log messages go to stderr.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s|%d|%s] ", instance ? instance : "?", (int)status, category ? category : "");
    vfprintf(stderr, message, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static void *must(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "host: %s not exported: %s\n", name, dlerror());
        exit(4);
    }
    return f;
}

#define CHECK(call, what)                                                 \
    do {                                                                  \
        fmi2Status s_ = (call);                                           \
        if (s_ > fmi2Warning) {                                           \
            fprintf(stderr, "host: %s returned status %d\n", what, (int)s_); \
            exit(3);                                                      \
        }                                                                 \
    } while (0)

int main(int argc, char **argv) {
    if (argc != 9) {
        fprintf(stderr, "usage: host BINARY.so GUID RESOURCE_URI START STOP STEP VR[,VR...] OUT.csv\n");
        return 2;
    }
    const char *binary = argv[1], *guid = argv[2], *resources = argv[3], *out_path = argv[8];
    double start = atof(argv[4]), stop = atof(argv[5]), step = atof(argv[6]);

    fmi2ValueReference vrs[512];
    size_t n = 0;
    for (char *tok = strtok(argv[7], ","); tok && n < 512; tok = strtok(NULL, ",")) vrs[n++] = (fmi2ValueReference)strtoul(tok, NULL, 10);

    void *lib = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "host: cannot load %s: %s\n", binary, dlerror());
        return 5;
    }
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)must(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)must(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)must(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_init = (fmi2ExitInitializationModeTYPE *)must(lib, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)must(lib, "fmi2DoStep");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)must(lib, "fmi2GetReal");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)must(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)must(lib, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("host", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate returned NULL\n");
        return 3;
    }
    CHECK(setup(c, fmi2False, 0.0, start, fmi2True, stop), "fmi2SetupExperiment");
    CHECK(enter(c), "fmi2EnterInitializationMode");
    CHECK(exit_init(c), "fmi2ExitInitializationMode");

    FILE *out = fopen(out_path, "w");
    if (!out) {
        perror(out_path);
        return 6;
    }
    fmi2Real values[512];
    long steps = (long)((stop - start) / step + 0.5);
    for (long k = 0; k <= steps; ++k) {
        double t = start + k * step;
        CHECK(get_real(c, vrs, n, values), "fmi2GetReal");
        fprintf(out, "%.17g", t);
        for (size_t i = 0; i < n; ++i) fprintf(out, ",%.17g", values[i]);
        fprintf(out, "\n");
        if (k < steps) CHECK(do_step(c, t, step, fmi2True), "fmi2DoStep");
    }
    fclose(out);
    CHECK(terminate(c), "fmi2Terminate");
    free_instance(c);
    if (dlclose(lib) != 0) {
        fprintf(stderr, "host: dlclose: %s\n", dlerror());
        return 7;
    }
    return 0;
}
