/*
 * edtsim's native front end of a pythonfmu FMU (Linux): binaries/linux64/<Model>.so.
 *
 * pythonfmu 0.7 ships one prebuilt wrapper, libpythonfmu-export.so, that runs the slave's
 * Python.  Used as it is by an FMI host that has no Python of its own (fmusim, OMSimulator,
 * Simulink, a plain C program) it fails in three ways, and in any host it is slow (4); each is
 * fixed here, in front of the unchanged wrapper (which the build stores beside this library as
 * <Model>.pythonfmu.so):
 *
 * 1. It needs libpython's symbols already in the process (the user had to LD_PRELOAD it, and
 *    set PYTHONHOME / PYTHONPATH).  Here the interpreter the FMU was built with is found from
 *    resources/edtsim-python.cfg (written by `edtsim build-fmus`; EDTSIM_FMU_PYTHON and
 *    EDTSIM_FMU_LIBPYTHON override it for another machine), loaded RTLD_GLOBAL, and
 *    initialised with its own prefix and site-packages, without installing signal handlers.
 *    The ROS 2 wheels' start-up hook (a .pth that re-executes the interpreter) is disarmed
 *    by its guard variable, which would otherwise replace the host process.
 * 2. At process exit (the wrapper has GNU-unique symbols, so a host's dlclose does not unload
 *    it) the wrapper finalised the interpreter it had started (Py_FinalizeEx from its worker
 *    thread), which crashed in the garbage collector while tearing down NumPy/SciPy/pymsis
 *    modules; and it then wrote into its freed interpreter state (see release_wrapper_state).
 *    Python is initialised here instead, so the wrapper never finalises it, and nobody does:
 *    an embedded interpreter with extension modules is not torn down safely; the process's
 *    exit releases it.  Both libraries stay mapped (RTLD_NODELETE).
 * 3. The wrapper drops every log message, errors included, unless the host turned on debug
 *    logging.  Here the wrapper always logs to this library, which passes warnings, errors and
 *    fatal messages to the host always and the rest only as the host's fmi2SetDebugLogging
 *    asks (FMI 2.0 §2.1.5).  A failure to find Python is reported the same way.
 *
 * 4. Each FMI call through the wrapper takes the GIL, builds Python lists and calls the slave by
 *    name (≈ 1.5–2.5 µs, ≈ 20 calls a step for the five FMUs).  In step mode the shim answers
 *    fmi2Set* and fmi2Get* of inputs and outputs itself, from a buffer it shares with the slave,
 *    and fmi2DoStep enters Python once ("the fast path" below; docs/fmu.md, "Speed").
 *
 * Everything else is forwarded unchanged.  Inside a process that already runs Python (fmpy,
 * edtsim's FMU transport) steps 1 and 2 are skipped.
 */
#define _GNU_SOURCE
#include <Python.h>
#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define SHIM_LOG_MAX 8192

/* ---- the wrapped pythonfmu library -------------------------------------------------- */

#define FMI2_FORWARDED(X)                                                                            \
    X(fmi2SetDebugLogging) X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetupExperiment)             \
    X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate) X(fmi2Reset)       \
    X(fmi2GetReal) X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString) X(fmi2SetReal)              \
    X(fmi2SetInteger) X(fmi2SetBoolean) X(fmi2SetString) X(fmi2GetFMUstate) X(fmi2SetFMUstate)      \
    X(fmi2FreeFMUstate) X(fmi2SerializedFMUstateSize) X(fmi2SerializeFMUstate)                       \
    X(fmi2DeSerializeFMUstate) X(fmi2GetDirectionalDerivative) X(fmi2SetRealInputDerivatives)       \
    X(fmi2GetRealOutputDerivatives) X(fmi2DoStep) X(fmi2CancelStep) X(fmi2GetStatus)                 \
    X(fmi2GetRealStatus) X(fmi2GetIntegerStatus) X(fmi2GetBooleanStatus) X(fmi2GetStringStatus)

static struct {
#define DECLARE(name) name##TYPE *name;
    FMI2_FORWARDED(DECLARE)
#undef DECLARE
} real;

static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;
static int loaded = 0;
static void (*wrapper_finalize)(void) = NULL;

/* pythonfmu 0.7 keeps its interpreter state in a static std::shared_ptr and also resets that
 * pointer from an __attribute__((destructor)) function.  At process exit the C++ static
 * destructor runs first (atexit order) and frees the shared state; the destructor function
 * then runs from _dl_fini and writes into the freed block: heap corruption, and a crash in
 * whatever frees memory next (Py_FinalizeEx's garbage collection, libgfortran's unit close).
 * Calling the wrapper's own finalizePythonInterpreter() first, from a handler registered
 * after the wrapper was loaded (so it runs before the wrapper's static destructors, at exit
 * or when this library is unloaded), empties the pointer while it is alive; both later
 * resets then find it empty. */
static void release_wrapper_state(void) {
    if (wrapper_finalize != NULL) wrapper_finalize();
    wrapper_finalize = NULL;
}

/* ---- one instance: the wrapped component and what the host asked of the logger ------- */

/* The fast path of one instance (see "the fast path" below). */
#define FAST_PLANS 8 /* input plans kept (distinct sets of inputs set between two steps) */
typedef struct {
    int claimed;               /* the slave gave its channel (fmus.slave.claim_for_shim) */
    int on;                    /* step mode: the shim answers sets and gets of inputs and outputs */
    int outputs_valid;         /* the buffer holds the slave's current outputs */
    int failed;                /* a Python call of the fast path raised: nothing more of it */
    Py_buffer view;            /* the slave's bytearray, shared */
    size_t n_vr;
    unsigned char *kinds;      /* FAST_* per value reference */
    uint32_t *offsets;         /* byte offset in the buffer per value reference */
    uint64_t *bits;            /* pending bit per input value reference */
    PyObject *step, *sync, *export_, *plan; /* the slave's _fast_step, _fast_sync, _fast_export, _fast_plan */
    PyObject *none;            /* Python's None */
    Py_ssize_t n_out;          /* outputs the shim writes from _fast_step's tuple (-1: the slave writes them) */
    int32_t *out_plan;         /* (kind, offset, is vector) of each output, in declared order */
    int n_plans;               /* input plans known: (kind, offset, is vector) of each input of a mask */
    uint64_t plan_mask[FAST_PLANS];
    Py_ssize_t plan_len[FAST_PLANS];
    int32_t *plans[FAST_PLANS];
    uint64_t mask;             /* inputs set since the last doStep */
    int check;                 /* a Real among them is not finite */
    int unsynced;              /* inputs set since the last _fast_sync: the slave's values lag */
    int time_valid;            /* last_time is the end of the last doStep (a fast one) */
    double last_time;
} Fast;

typedef struct {
    fmi2Component inner;
    Fast fast;
    fmi2CallbackFunctions host;      /* the host's callbacks */
    fmi2CallbackFunctions forwarded; /* what the wrapper gets: our logger, this instance as env */
    int debug_logging;               /* the host's fmi2SetDebugLogging / loggingOn */
    size_t n_categories;
    char **categories;
    char instance_name[256];
} Shim;

static void host_log(const fmi2CallbackFunctions *cb, fmi2ComponentEnvironment env, const char *instance,
                     fmi2Status status, const char *category, const char *fmt, ...) {
    if (cb == NULL || cb->logger == NULL) return;
    char text[SHIM_LOG_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    /* the logger's message is a format (FMI 2.0 §2.1.5): hand it over as an argument */
    cb->logger(env, instance, status, category, "%s", text);
}

static int category_wanted(const Shim *s, const char *category) {
    if (s->n_categories == 0) return 1;
    for (size_t i = 0; i < s->n_categories; ++i)
        if (category != NULL && strcmp(s->categories[i], category) == 0) return 1;
    return 0;
}

static void shim_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                        fmi2String message, ...) {
    Shim *s = (Shim *)env;
    if (s == NULL) return;
    int always = status == fmi2Warning || status == fmi2Error || status == fmi2Fatal;
    if (!always && !(s->debug_logging && category_wanted(s, category))) return;
    char text[SHIM_LOG_MAX];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    s->host.logger(s->host.componentEnvironment, instance, status, category, "%s", text);
}

/* ---- locating and starting Python ----------------------------------------------------- */

static char *trim(char *line) {
    char *end = line + strlen(line);
    while (end > line && (end[-1] == '\n' || end[-1] == '\r' || end[-1] == ' ')) *--end = '\0';
    while (*line == ' ') ++line;
    return line;
}

/* file:///a/b%20c → /a/b c (RFC 8089 as FMI 2.0 writes resource locations) */
static int uri_to_path(const char *uri, char *out, size_t size) {
    const char *p = uri;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
    size_t n = 0;
    for (; *p && n + 1 < size; ++p) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            out[n++] = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
    return *p == '\0';
}

typedef struct {
    char executable[PATH_MAX];
    char libpython[PATH_MAX];
    char modules[1024]; /* comma-separated modules that must import (the slave's dependencies) */
} PythonConfig;

static int read_config(const char *resources_uri, PythonConfig *cfg, char *error, size_t size) {
    memset(cfg, 0, sizeof *cfg);
    char dir[PATH_MAX], path[PATH_MAX + 32];
    if (!resources_uri || !uri_to_path(resources_uri, dir, sizeof dir)) {
        snprintf(error, size, "fmuResourceLocation '%s' is not a file URI", resources_uri ? resources_uri : "(null)");
        return 0;
    }
    snprintf(path, sizeof path, "%s/edtsim-python.cfg", dir);
    FILE *f = fopen(path, "r");
    if (f) {
        char line[PATH_MAX + 64];
        while (fgets(line, sizeof line, f)) {
            char *l = trim(line), *eq = strchr(l, '=');
            if (*l == '#' || eq == NULL) continue;
            *eq = '\0';
            const char *key = trim(l), *value = trim(eq + 1);
            if (strcmp(key, "executable") == 0) snprintf(cfg->executable, sizeof cfg->executable, "%s", value);
            if (strcmp(key, "libpython") == 0) snprintf(cfg->libpython, sizeof cfg->libpython, "%s", value);
            if (strcmp(key, "modules") == 0) snprintf(cfg->modules, sizeof cfg->modules, "%s", value);
        }
        fclose(f);
    }
    const char *env = getenv("EDTSIM_FMU_PYTHON");
    if (env && *env) snprintf(cfg->executable, sizeof cfg->executable, "%s", env);
    env = getenv("EDTSIM_FMU_LIBPYTHON");
    if (env && *env) snprintf(cfg->libpython, sizeof cfg->libpython, "%s", env);
    if (!cfg->libpython[0] || !cfg->executable[0]) {
        snprintf(error, size,
                 "%s names no Python (executable=, libpython=); set EDTSIM_FMU_PYTHON to the python executable "
                 "and EDTSIM_FMU_LIBPYTHON to its shared library (libpython3.X.so)",
                 path);
        return 0;
    }
    return 1;
}

/* The Python C API, looked up in the loaded libpython (this library links none). */
typedef struct {
    int (*IsInitialized)(void);
    void (*InitPythonConfig)(PyConfig *);
    PyStatus (*SetBytesString)(PyConfig *, wchar_t **, const char *);
    PyStatus (*InitializeFromConfig)(const PyConfig *);
    int (*StatusException)(PyStatus);
    void (*ConfigClear)(PyConfig *);
    PyThreadState *(*SaveThread)(void);
    PyGILState_STATE (*GILEnsure)(void);
    void (*GILRelease)(PyGILState_STATE);
    PyObject *(*ImportModule)(const char *);
    void (*DecRef)(PyObject *);
    void (*ErrFetch)(PyObject **, PyObject **, PyObject **);
    PyObject *(*ObjectStr)(PyObject *);
    const char *(*AsUTF8)(PyObject *);
    /* the fast path's (looked up in the running interpreter once it is there: fast_api) */
    PyObject *(*GetAttrString)(PyObject *, const char *);
    PyObject *(*CallObject)(PyObject *, PyObject *);
    PyObject *(*CallFunction)(PyObject *, const char *, ...);
    Py_ssize_t (*TupleSize)(PyObject *);
    PyObject *(*TupleGetItem)(PyObject *, Py_ssize_t);
    int (*BytesAsStringAndSize)(PyObject *, char **, Py_ssize_t *);
    long (*LongAsLong)(PyObject *);
    int (*GetBuffer)(PyObject *, Py_buffer *, int);
    void (*BufferRelease)(Py_buffer *);
    void (*IncRef)(PyObject *);
    int (*IsTrue)(PyObject *);
    void (*ErrClear)(void);
    PyObject *(*ErrOccurred)(void);
    PyObject *(*BuildValue)(const char *, ...);
    PyObject *(*TupleNew)(Py_ssize_t);
    int (*TupleSetItem)(PyObject *, Py_ssize_t, PyObject *);
    PyObject *(*SequenceGetItem)(PyObject *, Py_ssize_t);
    PyObject *(*FloatFromDouble)(double);
    double (*FloatAsDouble)(PyObject *);
    PyObject *(*LongFromLong)(long);
    PyObject *(*BoolFromLong)(long);
    PyObject *(*ObjectRepr)(PyObject *);
} PyApi;

static int lookup(void *lib, PyApi *api, char *error, size_t size) {
    struct { const char *name; void **slot; } table[] = {
        {"Py_IsInitialized", (void **)&api->IsInitialized},
        {"PyConfig_InitPythonConfig", (void **)&api->InitPythonConfig},
        {"PyConfig_SetBytesString", (void **)&api->SetBytesString},
        {"Py_InitializeFromConfig", (void **)&api->InitializeFromConfig},
        {"PyStatus_Exception", (void **)&api->StatusException},
        {"PyConfig_Clear", (void **)&api->ConfigClear},
        {"PyEval_SaveThread", (void **)&api->SaveThread},
        {"PyGILState_Ensure", (void **)&api->GILEnsure},
        {"PyGILState_Release", (void **)&api->GILRelease},
        {"PyImport_ImportModule", (void **)&api->ImportModule},
        {"Py_DecRef", (void **)&api->DecRef},
        {"PyErr_Fetch", (void **)&api->ErrFetch},
        {"PyObject_Str", (void **)&api->ObjectStr},
        {"PyUnicode_AsUTF8", (void **)&api->AsUTF8},
        {"PyObject_GetAttrString", (void **)&api->GetAttrString},
        {"PyObject_CallObject", (void **)&api->CallObject},
        {"PyObject_CallFunction", (void **)&api->CallFunction},
        {"PyTuple_Size", (void **)&api->TupleSize},
        {"PyTuple_GetItem", (void **)&api->TupleGetItem},
        {"PyBytes_AsStringAndSize", (void **)&api->BytesAsStringAndSize},
        {"PyLong_AsLong", (void **)&api->LongAsLong},
        {"PyObject_GetBuffer", (void **)&api->GetBuffer},
        {"PyBuffer_Release", (void **)&api->BufferRelease},
        {"Py_IncRef", (void **)&api->IncRef},
        {"PyObject_IsTrue", (void **)&api->IsTrue},
        {"PyErr_Occurred", (void **)&api->ErrOccurred},
        {"Py_BuildValue", (void **)&api->BuildValue},
        {"PyTuple_New", (void **)&api->TupleNew},
        {"PyTuple_SetItem", (void **)&api->TupleSetItem},
        {"PySequence_GetItem", (void **)&api->SequenceGetItem},
        {"PyFloat_FromDouble", (void **)&api->FloatFromDouble},
        {"PyFloat_AsDouble", (void **)&api->FloatAsDouble},
        {"PyLong_FromLong", (void **)&api->LongFromLong},
        {"PyBool_FromLong", (void **)&api->BoolFromLong},
        {"PyErr_Clear", (void **)&api->ErrClear},
        {"PyObject_Repr", (void **)&api->ObjectRepr},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i) {
        *table[i].slot = dlsym(lib, table[i].name);
        if (*table[i].slot == NULL) {
            snprintf(error, size, "the Python library has no %s (not CPython %d.%d?)", table[i].name, PY_MAJOR_VERSION,
                     PY_MINOR_VERSION);
            return 0;
        }
    }
    return 1;
}

/* Import each module of cfg->modules; on failure say which and why. */
static int check_modules(const PyApi *api, const PythonConfig *cfg, char *error, size_t size) {
    if (!cfg->modules[0]) return 1;
    int ok = 1;
    PyGILState_STATE gil = api->GILEnsure();
    char list[sizeof cfg->modules];
    snprintf(list, sizeof list, "%s", cfg->modules);
    for (char *save = NULL, *name = strtok_r(list, ",", &save); name && ok; name = strtok_r(NULL, ",", &save)) {
        name = trim(name);
        PyObject *mod = api->ImportModule(name);
        if (mod != NULL) {
            api->DecRef(mod);
            continue;
        }
        PyObject *type = NULL, *value = NULL, *tb = NULL;
        api->ErrFetch(&type, &value, &tb);
        PyObject *text = value ? api->ObjectStr(value) : NULL;
        const char *why = text ? api->AsUTF8(text) : NULL;
        snprintf(error, size, "Python module '%s' cannot be imported by %s: %s", name, cfg->executable,
                 why ? why : "unknown error");
        if (text) api->DecRef(text);
        if (type) api->DecRef(type);
        if (value) api->DecRef(value);
        if (tb) api->DecRef(tb);
        ok = 0;
    }
    api->GILRelease(gil);
    return ok;
}

static int start_python(const PythonConfig *cfg, char *error, size_t size) {
    void *running = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (running != NULL && ((int (*)(void))running)()) return 1; /* the host runs Python: use it */

    void *lib = dlopen(cfg->libpython, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE);
    if (lib == NULL) {
        snprintf(error, size, "cannot load the Python library '%s' (set EDTSIM_FMU_LIBPYTHON): %s", cfg->libpython,
                 dlerror());
        return 0;
    }
    PyApi api;
    if (!lookup(lib, &api, error, size)) return 0;
    if (api.IsInitialized()) return 1;

    /* The ROS 2 wheels' .pth hook re-executes sys.executable unless this guard is set: in an
     * embedded interpreter that would replace the host process. */
    setenv("_ROS_WHEELS_BOOTSTRAP_COMPLETE", "1", 0);
    PyConfig config;
    api.InitPythonConfig(&config);
    config.install_signal_handlers = 0; /* signals belong to the host */
    config.parse_argv = 0;
    PyStatus status = api.SetBytesString(&config, &config.program_name, cfg->executable);
    if (!api.StatusException(status)) status = api.InitializeFromConfig(&config);
    api.ConfigClear(&config);
    if (api.StatusException(status)) {
        snprintf(error, size, "Python (%s) failed to start: %s%s%s", cfg->executable,
                 status.func ? status.func : "", status.func ? ": " : "", status.err_msg ? status.err_msg : "");
        return 0;
    }
    api.SaveThread(); /* release the GIL: every later call takes it with PyGILState_Ensure */
    return check_modules(&api, cfg, error, size);
}

static int load_wrapper(char *error, size_t size) {
    Dl_info self;
    if (!dladdr((void *)&load_wrapper, &self) || self.dli_fname == NULL) {
        snprintf(error, size, "cannot locate this library's own file");
        return 0;
    }
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s", self.dli_fname);
    size_t n = strlen(path);
    if (n < 3 || strcmp(path + n - 3, ".so") != 0) {
        snprintf(error, size, "unexpected library name '%s'", path);
        return 0;
    }
    snprintf(path + n - 3, sizeof path - (n - 3), ".pythonfmu.so");
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (lib == NULL) {
        snprintf(error, size, "cannot load the pythonfmu wrapper '%s': %s", path, dlerror());
        return 0;
    }
#define RESOLVE(name)                                                                   \
    real.name = (name##TYPE *)dlsym(lib, #name);                                        \
    if (real.name == NULL) {                                                            \
        snprintf(error, size, "the pythonfmu wrapper '%s' does not export %s", path, #name); \
        return 0;                                                                       \
    }
    FMI2_FORWARDED(RESOLVE)
#undef RESOLVE
    wrapper_finalize = (void (*)(void))dlsym(lib, "finalizePythonInterpreter");
    if (wrapper_finalize != NULL && atexit(release_wrapper_state) != 0) {
        snprintf(error, size, "cannot register the exit handler of the pythonfmu wrapper");
        return 0;
    }
    return 1;
}

/* ---- the fast path ------------------------------------------------------------------- */
/* In step mode (after fmi2ExitInitializationMode, until fmi2Terminate, fmi2Reset, or an
 * fmi2SetFMUstate that restores another mode) the shim answers fmi2Set* of inputs and fmi2Get*
 * of outputs of types Real, Integer and Boolean itself, from a buffer it shares with the slave,
 * and fmi2DoStep crosses into Python once: the slave's _fast_step(t, h, mask, check, values)
 * gives the inputs set since the last step (mask: one bit per input signal; their values built
 * here from the buffer, in the order the slave's _fast_plan(mask) gave once) to the component,
 * steps, and returns the outputs, which the shim writes into the buffer as the wrapper would
 * convert them.  Any other call (another type, a parameter, an input read,
 * a list that mixes kinds, the FMU state, ...) goes through the wrapper as before, after
 * _fast_sync has stored the inputs the shim holds into the slave's values (those set since the
 * last step are then pending there, as if the wrapper had set them); a call that may change the slave's values or mode is followed
 * by _fast_export, which writes the slave's inputs and, in step mode, its outputs back into the
 * buffer and says whether the shim answers by itself from then on.  So every get sees the last
 * set, and the slave's state (fmi2GetFMUstate) always includes what was set.  A Python exception
 * in the fast path is reported as the wrapper reports one (fmi2Fatal, the same message); the
 * fast path is then off.  EDTSIM_FMU_FAST=0 switches it off: every call goes to the wrapper. */

enum { FAST_OTHER, FAST_REAL_IN, FAST_REAL_OUT, FAST_INT_IN, FAST_INT_OUT, FAST_BOOL_IN, FAST_BOOL_OUT };
#define FAST_PROTOCOL 2 /* fmus.slave.FAST_PROTOCOL */

static PyApi py;        /* the running interpreter's C API */
static int py_ready = 0;

static size_t fast_width(int kind) {
    return kind == FAST_REAL_IN || kind == FAST_REAL_OUT ? sizeof(double)
           : kind == FAST_INT_IN || kind == FAST_INT_OUT ? sizeof(int32_t)
           : kind == FAST_BOOL_IN || kind == FAST_BOOL_OUT ? 1 : 0;
}

/* a (kind, offset, is vector) entry of a plan: a kind of the three given, inside the buffer */
static int fast_slot_ok(const Fast *f, const int32_t *e, int real, int integer, int boolean) {
    int kind = e[0];
    size_t width = e[2] ? 3 * sizeof(double) : fast_width(kind);
    return (kind == real || (!e[2] && (kind == integer || kind == boolean))) && e[1] >= 0 &&
           (Py_ssize_t)((size_t)e[1] + width) <= f->view.len;
}

/* (GIL held) read the channel tuple of fmus.slave.EdtSlave._fast_channel into f */
static int fast_parse(Fast *f, PyObject *ch) {
    if (py.TupleSize(ch) != 10 || py.LongAsLong(py.TupleGetItem(ch, 0)) != FAST_PROTOCOL) return 0;
    char *kinds, *offsets, *bits, *out_plan;
    Py_ssize_t n, n_off, n_bits, n_plan;
    if (py.BytesAsStringAndSize(py.TupleGetItem(ch, 2), &kinds, &n) < 0 ||
        py.BytesAsStringAndSize(py.TupleGetItem(ch, 3), &offsets, &n_off) < 0 ||
        py.BytesAsStringAndSize(py.TupleGetItem(ch, 4), &bits, &n_bits) < 0 ||
        py.BytesAsStringAndSize(py.TupleGetItem(ch, 5), &out_plan, &n_plan) < 0)
        return 0;
    f->n_out = n_plan ? n_plan / (Py_ssize_t)(3 * sizeof(int32_t)) : -1;
    f->out_plan = (int32_t *)malloc(n_plan ? (size_t)n_plan : 1);
    if (f->out_plan == NULL) return 0;
    memcpy(f->out_plan, out_plan, (size_t)n_plan);
    if (n_off != n * (Py_ssize_t)sizeof(uint32_t) || n_bits != n * (Py_ssize_t)sizeof(uint64_t)) return 0;
    f->kinds = (unsigned char *)malloc(n ? (size_t)n : 1);
    f->offsets = (uint32_t *)malloc(n_off ? (size_t)n_off : 1);
    f->bits = (uint64_t *)malloc(n_bits ? (size_t)n_bits : 1);
    if (!f->kinds || !f->offsets || !f->bits) return 0;
    memcpy(f->kinds, kinds, (size_t)n);
    memcpy(f->offsets, offsets, (size_t)n_off);
    memcpy(f->bits, bits, (size_t)n_bits);
    f->n_vr = (size_t)n;
    if (py.GetBuffer(py.TupleGetItem(ch, 1), &f->view, PyBUF_WRITABLE) < 0) return 0;
    f->claimed = 1; /* from here the view is released by fast_release */
    for (size_t vr = 0; vr < f->n_vr; ++vr)
        if (f->kinds[vr] > FAST_BOOL_OUT || (Py_ssize_t)(f->offsets[vr] + fast_width(f->kinds[vr])) > f->view.len)
            return 0;
    for (Py_ssize_t i = 0; i < f->n_out; ++i)
        if (!fast_slot_ok(f, f->out_plan + 3 * i, FAST_REAL_OUT, FAST_INT_OUT, FAST_BOOL_OUT)) return 0;
    PyObject **fns[4] = {&f->step, &f->sync, &f->export_, &f->plan};
    for (int i = 0; i < 4; ++i) {
        *fns[i] = py.TupleGetItem(ch, 6 + i);
        if (*fns[i] == NULL) return 0;
        py.IncRef(*fns[i]);
    }
    f->none = py.BuildValue("");
    return f->none != NULL;
}

/* (GIL held) forget the channel */
static void fast_clear(Fast *f) {
    if (f->claimed) py.BufferRelease(&f->view);
    PyObject *refs[5] = {f->step, f->sync, f->export_, f->plan, f->none};
    for (int i = 0; i < 5; ++i)
        if (refs[i] != NULL) py.DecRef(refs[i]);
    for (int i = 0; i < f->n_plans; ++i) free(f->plans[i]);
    free(f->out_plan);
    free(f->kinds);
    free(f->offsets);
    free(f->bits);
    memset(f, 0, sizeof *f);
}

static void fast_release(Shim *s) {
    if (!py_ready) return;
    PyGILState_STATE gil = py.GILEnsure();
    fast_clear(&s->fast);
    py.GILRelease(gil);
}

/* Take the channel of the slave the wrapper has just constructed (fmi2Instantiate, fmi2Reset). */
static void fast_claim(Shim *s) {
    fast_release(s);
    const char *env = getenv("EDTSIM_FMU_FAST");
    if (!py_ready || (env != NULL && strcmp(env, "0") == 0)) return;
    PyGILState_STATE gil = py.GILEnsure();
    PyObject *mod = py.ImportModule("fmus.slave");
    PyObject *claim = mod ? py.GetAttrString(mod, "claim_for_shim") : NULL;
    PyObject *ch = claim ? py.CallObject(claim, NULL) : NULL;
    if (ch == NULL || !fast_parse(&s->fast, ch)) fast_clear(&s->fast);
    py.ErrClear(); /* no channel (another slave, an older fmus.slave): every call is forwarded */
    if (ch) py.DecRef(ch);
    if (claim) py.DecRef(claim);
    if (mod) py.DecRef(mod);
    py.GILRelease(gil);
}

/* (GIL held, released here) a Python call of the fast path raised: report it as the wrapper
 * does (pythonfmu's handle_py_exception, then cppfmu logs the message with fmi2Fatal). */
static fmi2Status fast_failed(Shim *s, PyGILState_STATE gil, const char *what) {
    PyObject *type = NULL, *value = NULL, *tb = NULL;
    py.ErrFetch(&type, &value, &tb);
    PyObject *repr = value ? py.ObjectRepr(value) : NULL;
    const char *text = repr ? py.AsUTF8(repr) : NULL;
    char message[SHIM_LOG_MAX];
    snprintf(message, sizeof message, "Fatal py exception encountered: %s\n%s", what, text ? text : "unknown error");
    py.ErrClear();
    PyObject *refs[4] = {repr, type, value, tb};
    for (int i = 0; i < 4; ++i)
        if (refs[i]) py.DecRef(refs[i]);
    s->fast.on = s->fast.outputs_valid = 0;
    s->fast.failed = 1;
    py.GILRelease(gil);
    if (s->host.logger) s->host.logger(s->host.componentEnvironment, s->instance_name, fmi2Fatal, "", "%s", message);
    return fmi2Fatal;
}

/* (GIL held) the values of the inputs of f->mask, in the order of the slave's _fast_plan(mask)
 * (a new reference; None when the plans kept are full: the slave reads the buffer itself) */
static PyObject *fast_values(Fast *f) {
    int p = 0;
    while (p < f->n_plans && f->plan_mask[p] != f->mask) ++p;
    if (p == f->n_plans) {
        if (p == FAST_PLANS) {
            py.IncRef(f->none);
            return f->none;
        }
        PyObject *b = py.CallFunction(f->plan, "K", (unsigned long long)f->mask);
        char *data;
        Py_ssize_t size;
        if (b == NULL || py.BytesAsStringAndSize(b, &data, &size) < 0) {
            if (b) py.DecRef(b);
            return NULL;
        }
        int32_t *plan = (int32_t *)malloc(size ? (size_t)size : 1);
        Py_ssize_t n = size / (Py_ssize_t)(3 * sizeof(int32_t));
        int ok = plan != NULL;
        if (ok) memcpy(plan, data, (size_t)size);
        for (Py_ssize_t i = 0; ok && i < n; ++i) ok = fast_slot_ok(f, plan + 3 * i, FAST_REAL_IN, FAST_INT_IN, FAST_BOOL_IN);
        py.DecRef(b);
        if (!ok) { /* not a plan of this buffer: the slave reads the buffer itself */
            free(plan);
            py.IncRef(f->none);
            return f->none;
        }
        f->plan_mask[p] = f->mask;
        f->plan_len[p] = n;
        f->plans[p] = plan;
        f->n_plans = p + 1;
    }
    const unsigned char *buf = (const unsigned char *)f->view.buf;
    const int32_t *plan = f->plans[p];
    PyObject *values = py.TupleNew(f->plan_len[p]);
    for (Py_ssize_t i = 0; values != NULL && i < f->plan_len[p]; ++i) {
        const int32_t *e = plan + 3 * i;
        const unsigned char *src = buf + e[1];
        PyObject *x = NULL;
        if (e[2]) {
            x = py.TupleNew(3);
            for (int k = 0; x != NULL && k < 3; ++k) {
                double d;
                memcpy(&d, src + k * sizeof(double), sizeof d);
                PyObject *item = py.FloatFromDouble(d);
                if (item == NULL || py.TupleSetItem(x, k, item) < 0) {
                    py.DecRef(x);
                    x = NULL;
                }
            }
        } else if (e[0] == FAST_REAL_IN) {
            double d;
            memcpy(&d, src, sizeof d);
            x = py.FloatFromDouble(d);
        } else if (e[0] == FAST_INT_IN) {
            int32_t v;
            memcpy(&v, src, sizeof v);
            x = py.LongFromLong(v);
        } else {
            x = py.BoolFromLong(*src);
        }
        if (x == NULL || py.TupleSetItem(values, i, x) < 0) {
            py.DecRef(values);
            values = NULL;
        }
    }
    return values;
}

/* (GIL held) write the outputs tuple into the buffer as pythonfmu's wrapper converts them
 * (PyFloat_AsDouble, PyLong_AsLong cast to fmi2Integer, PyObject_IsTrue); 0 on an error */
static int fast_write(Fast *f, PyObject *outs) {
    if (py.TupleSize(outs) != f->n_out) return 0;
    unsigned char *buf = (unsigned char *)f->view.buf;
    for (Py_ssize_t i = 0; i < f->n_out; ++i) {
        const int32_t *e = f->out_plan + 3 * i;
        unsigned char *dst = buf + e[1];
        PyObject *x = py.TupleGetItem(outs, i);
        if (x == NULL) return 0;
        if (e[2]) {
            for (int k = 0; k < 3; ++k) {
                PyObject *item = py.SequenceGetItem(x, k);
                double d = item ? py.FloatAsDouble(item) : -1.0;
                if (item) py.DecRef(item);
                if (item == NULL || (d == -1.0 && py.ErrOccurred())) return 0;
                memcpy(dst + k * sizeof d, &d, sizeof d);
            }
        } else if (e[0] == FAST_REAL_OUT) {
            double d = py.FloatAsDouble(x);
            if (d == -1.0 && py.ErrOccurred()) return 0;
            memcpy(dst, &d, sizeof d);
        } else if (e[0] == FAST_INT_OUT) {
            long v = py.LongAsLong(x);
            if (v == -1 && py.ErrOccurred()) return 0;
            int32_t w = (int32_t)v;
            memcpy(dst, &w, sizeof w);
        } else {
            int b = py.IsTrue(x);
            if (b < 0) return 0;
            *dst = (unsigned char)b;
        }
    }
    return 1;
}

/* Before a call that goes to the wrapper: the slave stores the inputs the shim holds. */
static fmi2Status fast_sync(Shim *s) {
    Fast *f = &s->fast;
    if (!f->on || !f->unsynced) return fmi2OK;
    PyGILState_STATE gil = py.GILEnsure();
    PyObject *r = py.CallFunction(f->sync, "Ki", (unsigned long long)f->mask, f->check);
    f->mask = 0;
    f->check = 0;
    f->unsynced = 0;
    if (r == NULL) return fast_failed(s, gil, "[sync] PyObject_CallMethod");
    py.DecRef(r);
    py.GILRelease(gil);
    return fmi2OK;
}

/* After a call that went to the wrapper and may have changed the slave's values or mode. */
static fmi2Status fast_export(Shim *s, fmi2Status status) {
    Fast *f = &s->fast;
    f->on = f->outputs_valid = 0;
    f->mask = 0;
    f->check = 0;
    f->unsynced = 0;
    if (!f->claimed || f->failed || status > fmi2Warning) return status;
    PyGILState_STATE gil = py.GILEnsure();
    PyObject *r = py.CallObject(f->export_, NULL);
    f->on = f->outputs_valid = r != NULL && py.IsTrue(r) == 1;
    if (r) py.DecRef(r);
    py.ErrClear();
    py.GILRelease(gil);
    return status;
}

static int fast_kinds_are(const Fast *f, const fmi2ValueReference vr[], size_t nvr, int kind) {
    for (size_t i = 0; i < nvr; ++i)
        if (vr[i] >= f->n_vr || f->kinds[vr[i]] != kind) return 0;
    return 1;
}

/* fmi2Set* of inputs in step mode: into the buffer; 0 if the call must go to the wrapper */
static int fast_set(Shim *s, const fmi2ValueReference vr[], size_t nvr, const void *value, int kind) {
    Fast *f = &s->fast;
    if (!f->on || !fast_kinds_are(f, vr, nvr, kind)) return 0;
    unsigned char *buf = (unsigned char *)f->view.buf;
    for (size_t i = 0; i < nvr; ++i) {
        unsigned char *dst = buf + f->offsets[vr[i]];
        if (kind == FAST_REAL_IN) {
            double x = ((const fmi2Real *)value)[i];
            memcpy(dst, &x, sizeof x);
            if (!isfinite(x)) f->check = 1;
        } else if (kind == FAST_INT_IN) {
            int32_t x = ((const fmi2Integer *)value)[i];
            memcpy(dst, &x, sizeof x);
        } else {
            *dst = ((const fmi2Boolean *)value)[i] != fmi2False;
        }
        f->mask |= f->bits[vr[i]];
    }
    f->unsynced = 1;
    return 1;
}

/* fmi2Get* of outputs in step mode: from the buffer; 0 if the call must go to the wrapper */
static int fast_get(Shim *s, const fmi2ValueReference vr[], size_t nvr, void *value, int kind) {
    Fast *f = &s->fast;
    if (!f->on || !f->outputs_valid || !fast_kinds_are(f, vr, nvr, kind)) return 0;
    const unsigned char *buf = (const unsigned char *)f->view.buf;
    for (size_t i = 0; i < nvr; ++i) {
        const unsigned char *src = buf + f->offsets[vr[i]];
        if (kind == FAST_REAL_OUT) {
            memcpy(&((fmi2Real *)value)[i], src, sizeof(double));
        } else if (kind == FAST_INT_OUT) {
            int32_t x;
            memcpy(&x, src, sizeof x);
            ((fmi2Integer *)value)[i] = x;
        } else {
            ((fmi2Boolean *)value)[i] = *src ? fmi2True : fmi2False;
        }
    }
    return 1;
}

/* ---- the FMI 2.0 functions ---------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static void free_shim(Shim *s) {
    if (s == NULL) return;
    for (size_t i = 0; i < s->n_categories; ++i) free(s->categories[i]);
    free(s->categories);
    free(s);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char error[2 * PATH_MAX] = "";
    pthread_mutex_lock(&load_lock);
    if (!loaded) {
        PythonConfig cfg;
        if (read_config(fmuResourceLocation, &cfg, error, sizeof error) && start_python(&cfg, error, sizeof error) &&
            load_wrapper(error, sizeof error)) {
            loaded = 1;
            char ignored[256];
            py_ready = lookup(RTLD_DEFAULT, &py, ignored, sizeof ignored); /* else: no fast path */
        }
    }
    pthread_mutex_unlock(&load_lock);
    if (!loaded) {
        host_log(functions, functions ? functions->componentEnvironment : NULL, instanceName, fmi2Fatal, "logStatusFatal",
                 "edtsim FMU: %s", error);
        return NULL;
    }
    Shim *s = (Shim *)calloc(1, sizeof *s);
    if (s == NULL) return NULL;
    s->host = *functions;
    s->forwarded = *functions;
    s->forwarded.logger = shim_logger;
    s->forwarded.componentEnvironment = s;
    s->debug_logging = loggingOn != fmi2False;
    snprintf(s->instance_name, sizeof s->instance_name, "%s", instanceName ? instanceName : "");
    s->inner = real.fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &s->forwarded, visible, fmi2True);
    if (s->inner == NULL) {
        host_log(functions, functions->componentEnvironment, instanceName, fmi2Fatal, "logStatusFatal",
                 "edtsim FMU: the slave could not be instantiated (see the messages above)");
        free_shim(s);
        return NULL;
    }
    fast_claim(s);
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Shim *s = (Shim *)c;
    if (s == NULL) return;
    fast_release(s);
    real.fmi2FreeInstance(s->inner);
    free_shim(s);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Shim *s = (Shim *)c;
    if (s == NULL) return fmi2Error;
    for (size_t i = 0; i < s->n_categories; ++i) free(s->categories[i]);
    free(s->categories);
    s->categories = NULL;
    s->n_categories = 0;
    s->debug_logging = loggingOn != fmi2False;
    if (nCategories > 0 && categories != NULL) {
        s->categories = (char **)calloc(nCategories, sizeof(char *));
        if (s->categories == NULL) return fmi2Error;
        for (size_t i = 0; i < nCategories; ++i) s->categories[i] = strdup(categories[i] ? categories[i] : "");
        s->n_categories = nCategories;
    }
    return fmi2OK; /* the wrapper keeps logging everything to shim_logger, which filters */
}

#define INNER(c) (((Shim *)(c))->inner)

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    return real.fmi2SetupExperiment(INNER(c), toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
}
/* a call forwarded with the fast path's bookkeeping: the slave first stores what the shim holds,
 * and (EXPORT) the buffer then gets the slave's values and mode back */
#define FORWARD(EXPORT, call)                                          \
    do {                                                               \
        Shim *s_ = (Shim *)c;                                          \
        if (fast_sync(s_) != fmi2OK) return fmi2Fatal;                 \
        fmi2Status status_ = (call);                                   \
        return (EXPORT) ? fast_export(s_, status_) : status_;          \
    } while (0)

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { FORWARD(1, real.fmi2EnterInitializationMode(INNER(c))); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { FORWARD(1, real.fmi2ExitInitializationMode(INNER(c))); }
fmi2Status fmi2Terminate(fmi2Component c) { FORWARD(1, real.fmi2Terminate(INNER(c))); }
fmi2Status fmi2Reset(fmi2Component c) {
    Shim *s = (Shim *)c;
    fmi2Status status = real.fmi2Reset(s->inner);
    fast_claim(s); /* the wrapper constructed a new slave, in instantiated mode */
    return status;
}

#define GET_SET(Type, CType, IN, OUT)                                                                         \
    fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CType value[]) {     \
        if (OUT != FAST_OTHER && fast_get((Shim *)c, vr, nvr, value, OUT)) return fmi2OK;                    \
        FORWARD(0, real.fmi2Get##Type(INNER(c), vr, nvr, value));                                             \
    }                                                                                                         \
    fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const CType value[]) { \
        if (IN != FAST_OTHER && fast_set((Shim *)c, vr, nvr, value, IN)) return fmi2OK;                      \
        FORWARD(((Shim *)c)->fast.on, real.fmi2Set##Type(INNER(c), vr, nvr, value));                         \
    }
GET_SET(Real, fmi2Real, FAST_REAL_IN, FAST_REAL_OUT)
GET_SET(Integer, fmi2Integer, FAST_INT_IN, FAST_INT_OUT)
GET_SET(Boolean, fmi2Boolean, FAST_BOOL_IN, FAST_BOOL_OUT)
GET_SET(String, fmi2String, FAST_OTHER, FAST_OTHER)
#undef GET_SET

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { FORWARD(0, real.fmi2GetFMUstate(INNER(c), state)); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { FORWARD(1, real.fmi2SetFMUstate(INNER(c), state)); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { return real.fmi2FreeFMUstate(INNER(c), state); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    return real.fmi2SerializedFMUstateSize(INNER(c), state, size);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    return real.fmi2SerializeFMUstate(INNER(c), state, bytes, size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    return real.fmi2DeSerializeFMUstate(INNER(c), bytes, size, state);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    return real.fmi2GetDirectionalDerivative(INNER(c), vUnknown, nUnknown, vKnown, nKnown, dvKnown, dvUnknown);
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    return real.fmi2SetRealInputDerivatives(INNER(c), vr, nvr, order, value);
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    return real.fmi2GetRealOutputDerivatives(INNER(c), vr, nvr, order, value);
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Fast *f = &((Shim *)c)->fast;
    if (!f->on) {
        f->time_valid = 0;
        return real.fmi2DoStep(INNER(c), currentCommunicationPoint, communicationStepSize,
                               noSetFMUStatePriorToCurrentPoint);
    }
    PyGILState_STATE gil = py.GILEnsure();
    PyObject *values = fast_values(f);
    PyObject *r = values == NULL ? NULL
                                 : py.CallFunction(f->step, "ddKiO", currentCommunicationPoint, communicationStepSize,
                                                   (unsigned long long)f->mask, f->check, values);
    if (values) py.DecRef(values);
    f->mask = 0;
    f->check = 0;
    f->time_valid = 0;
    int written = r != NULL && (r == f->none || fast_write(f, r));
    if (r) py.DecRef(r);
    if (!written) return fast_failed((Shim *)c, gil, "[doStep] PyObject_CallMethod");
    py.GILRelease(gil);
    f->outputs_valid = 1;
    f->time_valid = 1; /* cppfmu's fmi2LastSuccessfulTime after a completed step */
    f->last_time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return real.fmi2CancelStep(INNER(c)); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    return real.fmi2GetStatus(INNER(c), s, value);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    const Fast *f = &((Shim *)c)->fast;
    if (s == fmi2LastSuccessfulTime && f->time_valid && value != NULL) {
        *value = f->last_time;
        return fmi2OK;
    }
    return real.fmi2GetRealStatus(INNER(c), s, value);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    return real.fmi2GetIntegerStatus(INNER(c), s, value);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    return real.fmi2GetBooleanStatus(INNER(c), s, value);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    return real.fmi2GetStringStatus(INNER(c), s, value);
}
