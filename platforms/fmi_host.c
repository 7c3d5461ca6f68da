/*
 * fmi_host: one coupled plant + FD scenario through the FMI 2.0 Co-Simulation C ABI, built for
 * linux64 (gcc), aarch64 Linux (aarch64-linux-gnu-gcc) and win64 (x86_64-w64-mingw32-gcc) by
 * scripts/test-platforms, which runs the three (natively, under qemu-aarch64 and under wine)
 * and requires their outputs to be equal byte for byte.
 *
 *     fmi_host <ManipulatorPlant unzip dir> <ManipulatorFD unzip dir>
 *     fmi_host --system <ManipulatorFDSystem unzip dir>
 *
 * Like an importer, it reads guid, modelIdentifier and the value references of the variables it
 * uses from each modelDescription.xml, and loads binaries/<platform>/<modelIdentifier>.<ext>
 * (the folder of the platform it was compiled for: see PLATFORM below). The scenario is the one
 * of python/manipulator_fd/master.py: every 1 ms communication step the plant's tau[1..3] and
 * q_meas[1..3] go to the FD's inputs (also in the FD's initialization mode), then both step.
 * Four runs: an actuator-2 fault of -20 N.m and a sensor-3 fault of +11 deg at 4 s, each with
 * law 1 (super-twisting) and law 2 (suboptimal), 7 s. Every 100th step prints the coupling
 * signals, dtau_hat[1..3], r_tau[1..3], r_q[1..3], fault and t_fault; reals as the 16 hex digits
 * of their IEEE-754 bits, so equal text means bit-identical numbers. With --system the same
 * scenario runs in the one FMU that couples plant and FD in-process (plant variables prefixed
 * "plant."); it prints the same lines, and must print the same numbers.
 *
 * Exit status 0, or 1 with a message on stderr when loading or any FMI call fails.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#include <windows.h>
#define PLATFORM "win64"
#define EXT ".dll"
#else
#include <dlfcn.h>
#include <limits.h>
#if defined(__aarch64__)
/* The FMI 3.0 platform tuple: FMI 2.0 names no aarch64 folder, and binaries/linux64/ holds the
 * x86-64 library (docs/platforms.md, "The aarch64 folder"). */
#define PLATFORM "aarch64-linux"
#elif defined(__x86_64__)
#define PLATFORM "linux64"
#else
#error "fmi_host: unsupported platform"
#endif
#define EXT ".so"
#endif

/* The FMI 2.0 types and function signatures this host uses (fmi2TypesPlatform.h,
 * fmi2FunctionTypes.h). */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*FreeInstance)(fmi2Component);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                      fmi2Boolean, fmi2Real);
typedef fmi2Status (*Simple)(fmi2Component);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t,
                              const fmi2Real *);
typedef fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                                 fmi2Integer *);
typedef fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                                 const fmi2Integer *);
typedef fmi2Status (*GetBoolean)(fmi2Component, const fmi2ValueReference *, size_t,
                                 fmi2Boolean *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

/* One loaded FMU: its functions, its modelDescription.xml text and an instance. */
typedef struct {
    const char *label;
    char *xml;
    char guid[128];
    char id[128];
    char uri[4200];
    Instantiate instantiate;
    FreeInstance free_instance;
    SetupExperiment setup_experiment;
    Simple enter_init, exit_init, terminate;
    GetReal get_real;
    SetReal set_real;
    GetInteger get_integer;
    SetInteger set_integer;
    GetBoolean get_boolean;
    DoStep do_step;
    fmi2Component c;
} Fmu;

static void die(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fputs("fmi_host: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(1);
}

/* The FMU formats its messages itself and doubles '%', so the message is a format string
 * without arguments. Warnings and errors go to stderr (stdout is compared across platforms). */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s] status %d %s: ", instance ? instance : "?", (int)status,
            category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    long n;
    char *buf;
    if (!f) die("cannot open %s", path);
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0)
        die("cannot read %s", path);
    buf = malloc((size_t)n + 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) die("cannot read %s", path);
    buf[n] = '\0';
    fclose(f);
    return buf;
}

/* The value of attribute `name` in the XML element starting at `elem` (up to its '>'), copied
 * into out; 0 when the element has no such attribute. */
static int attribute(const char *elem, const char *name, char *out, size_t size) {
    const char *end = strchr(elem, '>');
    size_t len = strlen(name);
    const char *p = elem;
    while ((p = strstr(p, name)) && (!end || p < end)) {
        if (p[-1] == ' ' && p[len] == '=' && p[len + 1] == '"') {
            const char *v = p + len + 2, *q = strchr(v, '"');
            if (!q || (size_t)(q - v) >= size) return 0;
            memcpy(out, v, (size_t)(q - v));
            out[q - v] = '\0';
            return 1;
        }
        p += len;
    }
    return 0;
}

/* The value reference of the ScalarVariable called `name`. */
static fmi2ValueReference vr(const Fmu *m, const char *name) {
    const char *p = m->xml;
    char buf[128];
    while ((p = strstr(p, "<ScalarVariable "))) {
        if (attribute(p, "name", buf, sizeof buf) && strcmp(buf, name) == 0) {
            if (!attribute(p, "valueReference", buf, sizeof buf))
                die("%s: %s has no valueReference", m->label, name);
            return (fmi2ValueReference)strtoul(buf, NULL, 10);
        }
        p++;
    }
    die("%s: no variable %s in modelDescription.xml", m->label, name);
    return 0;
}

/* The value references of <prefix><name>[1..n]. */
static void vrs(const Fmu *m, const char *prefix, const char *name, int n,
                fmi2ValueReference *out) {
    char buf[96];
    for (int i = 0; i < n; i++) {
        snprintf(buf, sizeof buf, "%s%s[%d]", prefix, name, i + 1);
        out[i] = vr(m, buf);
    }
}

static void *symbol(void *lib, const Fmu *m, const char *name) {
#ifdef _WIN32
    void *f = (void *)GetProcAddress((HMODULE)lib, name);
#else
    void *f = dlsym(lib, name);
#endif
    if (!f) die("%s: %s not exported", m->label, name);
    return f;
}

/* Read <dir>/modelDescription.xml, load binaries/PLATFORM/<modelIdentifier>EXT, resolve the
 * functions. */
static void load(Fmu *m, const char *label, const char *dir) {
    char path[4096];
    const char *cs;
    void *lib;
    m->label = label;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    m->xml = read_file(path);
    if (!attribute(strstr(m->xml, "<fmiModelDescription"), "guid", m->guid, sizeof m->guid))
        die("%s: no guid", label);
    cs = strstr(m->xml, "<CoSimulation");
    if (!cs || !attribute(cs, "modelIdentifier", m->id, sizeof m->id))
        die("%s: no CoSimulation modelIdentifier", label);
#ifdef _WIN32
    snprintf(path, sizeof path, "%s\\binaries\\" PLATFORM "\\%s" EXT, dir, m->id);
    for (char *c = path; *c; c++)
        if (*c == '/') *c = '\\';
    lib = (void *)LoadLibraryA(path);
    if (!lib) die("%s: LoadLibrary(%s) failed: error %lu", label, path, GetLastError());
    {
        char full[4096];
        DWORD n = GetFullPathNameA(dir, sizeof full, full, NULL);
        if (n == 0 || n >= sizeof full) die("%s: GetFullPathName(%s) failed", label, dir);
        for (char *c = full; *c; c++)
            if (*c == '\\') *c = '/';
        snprintf(m->uri, sizeof m->uri, "file:///%s/resources", full);
    }
#else
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/%s" EXT, dir, m->id);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) die("%s: dlopen: %s", label, dlerror());
    {
        char full[PATH_MAX];
        if (!realpath(dir, full)) die("%s: realpath(%s) failed", label, dir);
        snprintf(m->uri, sizeof m->uri, "file://%s/resources", full);
    }
#endif
    m->instantiate = (Instantiate)symbol(lib, m, "fmi2Instantiate");
    m->free_instance = (FreeInstance)symbol(lib, m, "fmi2FreeInstance");
    m->setup_experiment = (SetupExperiment)symbol(lib, m, "fmi2SetupExperiment");
    m->enter_init = (Simple)symbol(lib, m, "fmi2EnterInitializationMode");
    m->exit_init = (Simple)symbol(lib, m, "fmi2ExitInitializationMode");
    m->terminate = (Simple)symbol(lib, m, "fmi2Terminate");
    m->get_real = (GetReal)symbol(lib, m, "fmi2GetReal");
    m->set_real = (SetReal)symbol(lib, m, "fmi2SetReal");
    m->get_integer = (GetInteger)symbol(lib, m, "fmi2GetInteger");
    m->set_integer = (SetInteger)symbol(lib, m, "fmi2SetInteger");
    m->get_boolean = (GetBoolean)symbol(lib, m, "fmi2GetBoolean");
    m->do_step = (DoStep)symbol(lib, m, "fmi2DoStep");
}

static void check(fmi2Status s, const Fmu *m, const char *call) {
    if (s > fmi2Warning) die("%s: %s returned status %d", m->label, call, (int)s);
}

#define CALL(m, f, ...) check((m)->f((m)->c, __VA_ARGS__), (m), #f)
#define CALL0(m, f) check((m)->f((m)->c), (m), #f)

static void start(Fmu *m, double t_end) {
    m->c = m->instantiate(m->label, fmi2CoSimulation, m->guid, m->uri, &CALLBACKS, 0, 0);
    if (!m->c) die("%s: fmi2Instantiate returned NULL", m->label);
    CALL(m, setup_experiment, 0, 0.0, 0.0, 1, t_end);
    CALL0(m, enter_init);
}

static void set_int(Fmu *m, const char *prefix, const char *name, int value) {
    char buf[96];
    fmi2ValueReference r;
    snprintf(buf, sizeof buf, "%s%s", prefix, name);
    r = vr(m, buf);
    CALL(m, set_integer, &r, 1, &value);
}

static void set_real(Fmu *m, const char *prefix, const char *name, double value) {
    char buf[96];
    fmi2ValueReference r;
    snprintf(buf, sizeof buf, "%s%s", prefix, name);
    r = vr(m, buf);
    CALL(m, set_real, &r, 1, &value);
}

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

static void print_reals(const double *x, int n) {
    for (int i = 0; i < n; i++) printf(" %016" PRIx64, bits(x[i]));
}

/* One coupled run: the plant's built-in fault (kind 1 actuator [N.m], 2 sensor [rad]) and the
 * FD's input law. plant == fd is the composed FMU, whose plant variables carry "plant.". */
static void run(Fmu *plant, Fmu *fd, const char *name, int kind, int joint, double value,
                int law) {
    const int composed = plant == fd;
    const char *pp = composed ? "plant." : "";
    const double h = 1e-3, t_end = 7.0;
    const int n = 7000;
    fmi2ValueReference p_out[6], f_in[6], f_dtau[3], f_bool[6], f_fault, f_t_fault;
    double coupling[6], dtau[3], t_fault;
    fmi2Boolean flags[6];
    fmi2Integer fault;

    vrs(plant, pp, "tau", 3, p_out);
    vrs(plant, pp, "q_meas", 3, p_out + 3);
    vrs(fd, "", "dtau_hat", 3, f_dtau);
    vrs(fd, "", "r_tau", 3, f_bool);
    vrs(fd, "", "r_q", 3, f_bool + 3);
    f_fault = vr(fd, "fault");
    f_t_fault = vr(fd, "t_fault");

    start(plant, t_end);
    set_int(plant, pp, "fault_kind", kind);
    set_int(plant, pp, "fault_joint", joint);
    set_real(plant, pp, "fault_value", value);
    set_real(plant, pp, "fault_time", 4.0);
    if (composed) {
        set_int(fd, "", "law", law);
    } else {
        vrs(fd, "", "tau", 3, f_in);
        vrs(fd, "", "q_meas", 3, f_in + 3);
        CALL0(plant, exit_init);
        start(fd, t_end);
        set_int(fd, "", "law", law);
        CALL(plant, get_real, p_out, 6, coupling);
        CALL(fd, set_real, f_in, 6, coupling);
    }
    CALL0(fd, exit_init);

    printf("run %s law %d\n", name, law);
    for (int k = 0; k <= n; k++) {
        const double t = k * h;
        CALL(plant, get_real, p_out, 6, coupling);
        if (!composed) CALL(fd, set_real, f_in, 6, coupling);
        if (k % 100 == 0) {
            CALL(fd, get_real, f_dtau, 3, dtau);
            CALL(fd, get_boolean, f_bool, 6, flags);
            CALL(fd, get_integer, &f_fault, 1, &fault);
            CALL(fd, get_real, &f_t_fault, 1, &t_fault);
            printf("%5d", k);
            print_reals(coupling, 6);
            print_reals(dtau, 3);
            printf(" %d%d%d %d%d%d %d", flags[0] != 0, flags[1] != 0, flags[2] != 0,
                   flags[3] != 0, flags[4] != 0, flags[5] != 0, (int)fault);
            print_reals(&t_fault, 1);
            putchar('\n');
        }
        if (k == n) break;
        CALL(plant, do_step, t, h, 1);
        if (!composed) CALL(fd, do_step, t, h, 1);
    }
    CALL0(plant, terminate);
    plant->free_instance(plant->c);
    if (!composed) {
        CALL0(fd, terminate);
        fd->free_instance(fd->c);
    }
}

int main(int argc, char **argv) {
    Fmu plant, fd, *p = &plant, *f = &fd;
    if (argc != 3) {
        fprintf(stderr, "usage: fmi_host <ManipulatorPlant dir> <ManipulatorFD dir>\n"
                        "       fmi_host --system <ManipulatorFDSystem dir>\n");
        return 2;
    }
    memset(&plant, 0, sizeof plant);
    memset(&fd, 0, sizeof fd);
    if (strcmp(argv[1], "--system") == 0) {
        load(&plant, "system", argv[2]);
        f = p;
    } else {
        load(&plant, "plant", argv[1]);
        load(&fd, "fd", argv[2]);
    }
    fprintf(stderr, "fmi_host: platform %s\n", PLATFORM);
#ifdef _WIN32
    _setmode(_fileno(stdout), _O_BINARY); /* "\n", not "\r\n": the text is compared */
#endif
    for (int law = 1; law <= 2; law++) {
        run(p, f, "actuator 2 -20 N.m", 1, 2, -20.0, law);
        run(p, f, "sensor 3 +11 deg", 2, 3, 11.0 * (3.14159265358979323846 / 180.0), law);
    }
    fflush(stdout);
    return 0;
}
