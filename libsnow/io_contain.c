/* Contained loads (docs/security.md, "Contained loads"): the system HDF5
 * (Debian 12: 1.10.8) can crash inside its own decoders on a crafted file
 * before libsnow sees a value (fuzz/hdf5_1.10_crashes/). So the file is
 * first loaded by a fork()ed child under memory, CPU and wall-clock limits;
 * the child reports its status and message, or the loaded grid
 * (io_contain_wire.c), through a pipe and _exit()s. This process never runs
 * HDF5 on the file: a memory error HDF5 makes without crashing stays in
 * the child too.
 *
 * The child must work in a copy of a possibly multithreaded process (Python,
 * OpenMP pools): it only calls snow_grid_load (stat, stdio, malloc, HDF5 —
 * no OpenMP), write() and _exit(), never exit(): no atexit handler of the
 * host (HDF5's library shutdown, Python's) runs, no inherited stdio buffer is
 * flushed twice. glibc's fork leaves malloc and stdio usable in the child;
 * HDF5's own lock is the caller's to keep free (io.h). */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "io_contain.h"
#include "param_internal.h"

#if SNOW_CONTAIN_FORK
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

#define SNOW_PARAM_STRUCT snow_contain_def
static const snow_param_info contain_params[] = {SNOW_CONTAIN_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(contain, contain_params)
#undef SNOW_PARAM_STRUCT

snow_contain_def snow_contain_def_default(void)
{
    snow_contain_def def;
    memset(&def, 0, sizeof def);
    snow_param_table_defaults(contain_params, snow_contain_param_count(), &def);
    def.cookie = SNOW_COOKIE;
    return def;
}

snow_status snow_contain_def_validate(const snow_contain_def *def)
{
    SNOW_CHECK_DEF(def, "snow_contain_def");
    return snow_param_table_check(contain_params, snow_contain_param_count(), def, "snow_contain_def");
}

int snow_contain_available(void)
{
    return SNOW_CONTAIN_FORK;
}

#if SNOW_CONTAIN_FORK

/* The automatic limits (docs/security.md). Time: generous for an honest
 * load (this machine decompresses >= 50 MiB/s), so only a hang reaches it. */
enum { SECONDS_BASE = 60 };
#define MIB 1048576.0

static double auto_seconds(long long file_size)
{
    return SECONDS_BASE + (double)file_size / MIB;
}

/* Memory: what the load may legitimately allocate — the voxel arrays (9 bytes
 * a voxel) and the extra-array budget, but never more than the datasets of
 * this file may declare (io_read.c: at most 1100 x the bytes they store +
 * 1 MiB each) — three times over (HDF5's chunk and conversion buffers beside
 * the arrays), plus 256 MiB for HDF5 itself. */
static int64_t auto_bytes(long long file_size, const snow_load_def *d)
{
    const double limit = 4e18;
    double by_def = (double)d->max_voxels * 9.0 + (double)d->max_array_bytes;
    double by_file = 1100.0 * (double)file_size + 4.0 * MIB;
    double need = 3.0 * (by_def < by_file ? by_def : by_file) + 256.0 * MIB;
    return need > limit ? (int64_t)limit : (int64_t)need;
}

/* What the child sends: a fixed header, then `length` message bytes. */
enum { RECORD_MAGIC = 0x534e4f43 /* "SNOC" */, MESSAGE_MAX = 1024 };
typedef struct record {
    uint32_t magic;
    int32_t status;
    uint32_t length;
} record;

/* Bytes mapped now (Linux /proc/self/statm); -1 where unknown. The child
 * inherits them, so its address-space limit is this plus its budget. */
static long long mapped_bytes(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    if (f == NULL) return -1;
    long long pages = -1;
    if (fscanf(f, "%lld", &pages) != 1) pages = -1;
    fclose(f);
    long page = sysconf(_SC_PAGESIZE);
    return pages < 0 || page <= 0 ? -1 : pages * (long long)page;
}

static void set_limit(int resource, rlim_t value)
{
    struct rlimit r;
    if (getrlimit(resource, &r) != 0) return;
    if (r.rlim_max != RLIM_INFINITY && value > r.rlim_max) value = r.rlim_max;
    if (r.rlim_cur != RLIM_INFINITY && r.rlim_cur <= value) return; /* already tighter */
    r.rlim_cur = value;
    if (r.rlim_max == RLIM_INFINITY || r.rlim_max > value + 1) r.rlim_max = value + 1;
    (void)setrlimit(resource, &r);
}

/* The child: limits, the load, the record, _exit. Never returns. */
static void child_main(int fd, const char *path, const snow_load_def *def, long long as_limit,
                       double seconds)
{
    set_limit(RLIMIT_CORE, 0); /* a crash here writes no core file */
    /* A backstop if the parent cannot kill it (the parent's wall clock is the limit). */
    set_limit(RLIMIT_CPU, (rlim_t)ceil(seconds) + 1);
    if (as_limit > 0) set_limit(RLIMIT_AS, (rlim_t)as_limit);
    snow_grid *g = NULL;
    snow_status rc = snow_grid_load(path, def, &g);
    const char *msg = rc == SNOW_OK ? "" : snow_last_error();
    size_t n = strlen(msg);
    if (n > MESSAGE_MAX) n = MESSAGE_MAX;
    record rec = {RECORD_MAGIC, (int32_t)rc, (uint32_t)n};
    int bad = snow_wire_write(fd, &rec, sizeof rec) != 0 || snow_wire_write(fd, msg, n) != 0
              || (rc == SNOW_OK && snow_wire_send_grid(fd, g) != 0);
    /* g is not freed: _exit returns every page at once. */
    _exit(bad ? 1 : 0);
}

/* Waits for the child; *status_out gets waitpid's status, 0 when the host
 * reaps children itself (SIGCHLD ignored: ECHILD). */
static void reap(pid_t pid, int *status_out)
{
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            status = 0;
            break;
        }
    }
    *status_out = status;
}

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGABRT: return "SIGABRT";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGKILL: return "SIGKILL";
    case SIGXCPU: return "SIGXCPU";
    default: return "a signal";
    }
}

/* The verdict on a child that sent no complete record. The HDF5 version
 * comes from the headers, not H5get_libversion: any HDF5 call takes HDF5's
 * global lock, and another thread forking its own contained load while this
 * one holds it leaves that child waiting on it for good (a false timeout at
 * max_seconds; seen with three threads loading at once under load). HDF5's
 * own check at its first call aborts when the library is not the headers'. */
static snow_status child_died(int wstatus, double seconds, long long as_budget)
{
    const unsigned maj = H5_VERS_MAJOR, min = H5_VERS_MINOR, rel = H5_VERS_RELEASE;
    if (WIFSIGNALED(wstatus) && WTERMSIG(wstatus) == SIGXCPU)
        return snow_fail(SNOW_ERR_LIMIT, "reading it took more than %.0f s of CPU in HDF5 %u.%u.%u "
                         "(snow_contain_def.max_seconds); the file is damaged or hostile", seconds, maj, min, rel);
    if (WIFSIGNALED(wstatus))
        return snow_fail(SNOW_ERR_FORMAT, "HDF5 %u.%u.%u crashed while reading it (signal %d, %s) in the "
                         "contained load; the file is damaged or hostile (docs/security.md)",
                         maj, min, rel, WTERMSIG(wstatus), signal_name(WTERMSIG(wstatus)));
    if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) != 0)
        return snow_fail(SNOW_ERR_FORMAT, "HDF5 %u.%u.%u crashed while reading it (the contained load "
                         "aborted with exit status %d, as a sanitizer does on a memory error or past the "
                         "load's %lld MiB limit); "
                         "the file is damaged or hostile (docs/security.md)", maj, min, rel,
                         WEXITSTATUS(wstatus), as_budget / 1048576);
    return snow_fail(SNOW_ERR_FORMAT, "HDF5 %u.%u.%u crashed while reading it (the contained load ended "
                     "without a result); the file is damaged or hostile (docs/security.md)", maj, min, rel);
}

/* Runs the child and turns what it sent, or how it ended, into a status;
 * SNOW_OK: *out is the grid it loaded. */
static snow_status contained_load(const char *path, const snow_load_def *def, double seconds,
                                  long long budget, snow_grid **out)
{
    long long mapped = mapped_bytes();
    long long as_limit = mapped < 0 ? 0 : mapped + budget;
    int fds[2];
    SNOW_RETURN_IF(pipe(fds) != 0, SNOW_ERR_NOMEM, "cannot start the contained load: pipe: %s", strerror(errno));
    (void)fcntl(fds[0], F_SETFD, FD_CLOEXEC);
    (void)fcntl(fds[1], F_SETFD, FD_CLOEXEC);
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        child_main(fds[1], path, def, as_limit, seconds);
    }
    int fork_errno = errno;
    close(fds[1]);
    if (pid < 0) {
        close(fds[0]);
        return snow_fail(SNOW_ERR_NOMEM, "cannot start the contained load: fork: %s", strerror(fork_errno));
    }
    snow_wire w = {fds[0], snow_wire_now() + seconds, 0};
    record rec;
    char msg[MESSAGE_MAX + 1];
    snow_status rc = SNOW_ERR_IO;
    int record_ok = 0; /* a whole record came */
    if (snow_wire_read(&w, &rec, sizeof rec) == 0 && rec.magic == RECORD_MAGIC && rec.length <= MESSAGE_MAX
        && rec.status >= SNOW_OK && rec.status <= SNOW_ERR_INTERNAL && snow_wire_read(&w, msg, rec.length) == 0) {
        record_ok = 1;
        msg[rec.length] = '\0';
        rc = rec.status == SNOW_OK ? snow_wire_receive_grid(&w, def, out) : (snow_status)rec.status;
    }
    /* receive's SNOW_ERR_IO: the pipe ended early; its other failures are this process's own
     * (out of memory for the copy), and the child, still writing, is stopped. */
    int grid_ok = record_ok && rec.status == SNOW_OK;
    int own_failure = grid_ok && rc != SNOW_OK && rc != SNOW_ERR_IO;
    close(fds[0]);
    if (w.timed_out || own_failure) kill(pid, SIGKILL);
    int wstatus;
    reap(pid, &wstatus);
    if (own_failure) return rc;
    int clean_exit = wstatus == 0 || (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
    if (rc == SNOW_OK && clean_exit) return SNOW_OK;
    if (rc == SNOW_OK) { /* a child that sent a grid, then died (a report at exit): a crash all the same */
        snow_grid_free(*out);
        *out = NULL;
    }
    if (w.timed_out)
        return snow_fail(SNOW_ERR_LIMIT, "reading it took more than %.3g s (snow_contain_def.max_seconds); "
                         "the file is damaged or hostile, or larger than the limit allows", seconds);
    if (!record_ok || grid_ok || !clean_exit) return child_died(wstatus, seconds, budget);
    if (rc == SNOW_ERR_NOMEM && as_limit > 0)
        return snow_fail(SNOW_ERR_LIMIT, "%s (in the contained load, limited to %lld MiB: "
                         "snow_contain_def.max_bytes)", msg, budget / 1048576);
    return snow_fail(rc, "%s", msg);
}

#endif

snow_status snow_grid_load_contained(const char *path, const snow_load_def *def,
                                     const snow_contain_def *contain, snow_grid **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_grid_load_contained: out is NULL");
    *out = NULL;
    SNOW_RETURN_IF(path == NULL || path[0] == '\0', SNOW_ERR_ARGUMENT,
                   "snow_grid_load_contained: path is NULL or empty");
    snow_load_def d = snow_load_def_default();
    if (def != NULL) {
        SNOW_CHECK_DEF(def, "snow_load_def");
        d = *def;
    }
    snow_contain_def c = snow_contain_def_default();
    if (contain != NULL) {
        SNOW_FORWARD(snow_contain_def_validate(contain));
        c = *contain;
    }
#if SNOW_CONTAIN_FORK
    /* Arguments and files the child would refuse anyway are refused here,
     * without a process: snow_grid_load's own checks come first there. */
    struct stat st;
    if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
        double seconds = c.max_seconds > 0 ? c.max_seconds : auto_seconds((long long)st.st_size);
        long long budget = c.max_bytes > 0 ? (long long)c.max_bytes : auto_bytes((long long)st.st_size, &d);
        snow_status rc = contained_load(path, &d, seconds, budget, out);
        /* The child's own messages already start with the path. */
        if (rc != SNOW_OK && strncmp(snow_last_error(), path, strlen(path)) != 0) snow_error_prefix("%s", path);
        return rc;
    }
#endif
    /* Not a regular file (snow_grid_load says what it is instead), or no fork here. */
    return snow_grid_load(path, &d, out);
}
