/* A minimal C host for the memory checks (scripts/reliability.sh runs it under valgrind):
 *
 *   host cycles SO GUID RESOURCE_URI N STEPS INPUT_VR   N x (instantiate, initialise, STEPS
 *       steps with a changing input, FMU state get/serialize/deserialize/set/free, the error
 *       paths that build messages, reset, terminate, free)
 *   host dlopen SO GUID RESOURCE_URI N                  N x (dlopen, one short cycle, dlclose)
 *
 * Exit status: 0 if every call returned what it should, 1 otherwise (with the reason). */
#include <dlfcn.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *Comp;
typedef unsigned int Vr;
typedef void (*Logger)(void *, const char *, int, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocate)(size_t, size_t);
    void (*free_memory)(void *);
    void (*step_finished)(void *, int);
    void *env;
} Callbacks;

enum { OK = 0, WARNING = 1, DISCARD = 2, ERROR = 3 };

static long messages;

static void logger(void *env, const char *name, int status, const char *cat, const char *fmt, ...) {
    char buf[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    (void)env, (void)name, (void)status, (void)cat;
    messages++;
}

#define FUNCS(X)                                                                   \
    X(Comp, Instantiate, (const char *, int, const char *, const char *, const Callbacks *, int, int)) \
    X(void, FreeInstance, (Comp))                                                  \
    X(int, SetupExperiment, (Comp, int, double, double, int, double))              \
    X(int, EnterInitializationMode, (Comp))                                        \
    X(int, ExitInitializationMode, (Comp))                                         \
    X(int, Terminate, (Comp))                                                      \
    X(int, Reset, (Comp))                                                          \
    X(int, GetReal, (Comp, const Vr *, size_t, double *))                          \
    X(int, SetReal, (Comp, const Vr *, size_t, const double *))                    \
    X(int, DoStep, (Comp, double, double, int))                                    \
    X(int, GetFMUstate, (Comp, void **))                                           \
    X(int, SetFMUstate, (Comp, void *))                                            \
    X(int, FreeFMUstate, (Comp, void **))                                          \
    X(int, SerializedFMUstateSize, (Comp, void *, size_t *))                       \
    X(int, SerializeFMUstate, (Comp, void *, char *, size_t))                      \
    X(int, DeSerializeFMUstate, (Comp, const char *, size_t, void **))             \
    X(int, SetDebugLogging, (Comp, int, size_t, const char *const *))

#define DECL(ret, name, args) static ret(*fmi2##name) args;
FUNCS(DECL)

static int load(void *lib) {
#define SYM(ret, name, args)                                                       \
    *(void **)(&fmi2##name) = dlsym(lib, "fmi2" #name);                            \
    if (!fmi2##name) {                                                             \
        fprintf(stderr, "host: symbol fmi2" #name " missing\n");                  \
        return 0;                                                                  \
    }
    FUNCS(SYM)
    return 1;
}

#define EXPECT(call, want)                                                         \
    do {                                                                           \
        int s_ = (call);                                                           \
        if (s_ != (want)) {                                                        \
            fprintf(stderr, "host: cycle %ld: %s returned %d, expected %d\n", k, #call, s_, want); \
            return 0;                                                              \
        }                                                                          \
    } while (0)

static const Callbacks callbacks = {logger, NULL, NULL, NULL, NULL};

/* One instance from instantiate to free; `steps` = 0 only instantiates and frees. */
static int cycle(long k, const char *guid, const char *res, int steps, Vr input) {
    Comp c = fmi2Instantiate("memcheck", 1, guid, res, &callbacks, 0, k % 2);
    if (!c) {
        fprintf(stderr, "host: cycle %ld: fmi2Instantiate returned NULL\n", k);
        return 0;
    }
    if (steps > 0) {
        double t = 0.0, h = 1e-3, x, out[4];
        Vr vrs[4] = {0, 1, 2, 3}, bad = 999999;
        void *st = NULL, *back = NULL;
        size_t n = 0;
        EXPECT(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        EXPECT(fmi2EnterInitializationMode(c), OK);
        EXPECT(fmi2ExitInitializationMode(c), OK);
        for (int i = 0; i < steps; i++, t += h) {
            x = 0.5 * sin(0.1 * (double)(k + i));
            EXPECT(fmi2SetReal(c, &input, 1, &x), OK);
            EXPECT(fmi2DoStep(c, t, h, 1), OK);
            EXPECT(fmi2GetReal(c, vrs, 4, out), OK);
        }
        EXPECT(fmi2GetFMUstate(c, &st), OK);
        EXPECT(fmi2SerializedFMUstateSize(c, st, &n), OK);
        char *bytes = malloc(n);
        EXPECT(fmi2SerializeFMUstate(c, st, bytes, n), OK);
        EXPECT(fmi2DeSerializeFMUstate(c, bytes, n, &back), OK);
        bytes[n / 2] ^= 0x55; /* corrupted: rejected with a message */
        void *none = NULL;
        EXPECT(fmi2DeSerializeFMUstate(c, bytes, n, &none), ERROR);
        free(bytes);
        EXPECT(fmi2SetFMUstate(c, back), OK);
        EXPECT(fmi2FreeFMUstate(c, &back), OK);
        if (k % 3 == 0) /* left for fmi2FreeInstance to free */
            st = NULL;
        else
            EXPECT(fmi2FreeFMUstate(c, &st), OK);
        /* Error paths: each builds and logs a message. */
        x = NAN;
        EXPECT(fmi2SetReal(c, &input, 1, &x), ERROR);
        EXPECT(fmi2GetReal(c, &bad, 1, out), ERROR);
        EXPECT(fmi2DoStep(c, t, 0.0, 1), ERROR);
        EXPECT(fmi2DoStep(c, t + 1.0, h, 1), ERROR);
        const char *cat = "logNoSuchCategory";
        EXPECT(fmi2SetDebugLogging(c, 1, 1, &cat), ERROR);
        /* A numerical fault: the state overflows to inf and the step is discarded (the plant
           integrates any finite state, so 1e300 alone is not enough). */
        x = DBL_MAX;
        EXPECT(fmi2SetReal(c, &input, 1, &x), OK);
        EXPECT(fmi2DoStep(c, t, h, 1), DISCARD);
        if (k % 2 == 0) {
            EXPECT(fmi2Reset(c), OK);
        } else {
            EXPECT(fmi2Terminate(c), OK);
        }
    }
    fmi2FreeInstance(c);
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: host cycles|dlopen SO GUID RESOURCE_URI N [STEPS INPUT_VR]\n");
        return 2;
    }
    const char *mode = argv[1], *so = argv[2], *guid = argv[3], *res = argv[4];
    long n = atol(argv[5]);
    int steps = argc > 6 ? atoi(argv[6]) : 10;
    Vr input = argc > 7 ? (Vr)atol(argv[7]) : 0;
    if (strcmp(mode, "cycles") == 0) {
        void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
        if (!lib || !load(lib)) {
            fprintf(stderr, "host: cannot load %s: %s\n", so, dlerror());
            return 1;
        }
        for (long k = 0; k < n; k++)
            if (!cycle(k, guid, res, steps, input))
                return 1;
        dlclose(lib);
    } else {
        for (long k = 0; k < n; k++) {
            void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
            if (!lib || !load(lib)) {
                fprintf(stderr, "host: cannot load %s: %s\n", so, dlerror());
                return 1;
            }
            if (!cycle(k, guid, res, 2, input))
                return 1;
            if (dlclose(lib) != 0) {
                fprintf(stderr, "host: dlclose: %s\n", dlerror());
                return 1;
            }
        }
    }
    printf("host: %s %ld x %s: ok, %ld messages logged\n", mode, n, so, messages);
    return 0;
}
