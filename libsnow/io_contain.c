/* Contained loads (docs/security.md, "Contained loads"): the system HDF5
 * (Debian 12: 1.10.8) can crash inside its own decoders on a crafted file
 * before libsnow sees a value (fuzz/hdf5_1.10_crashes/). So the file is
 * first loaded by a fork()ed child under memory, CPU and wall-clock limits;
 * the child reports its status and message through a pipe and _exit()s.
 * Only when the child loaded the file does this process load it too.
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

#include "io_common.h"

#if defined(_WIN32)
#define SNOW_CONTAIN_FORK 0
#else
#define SNOW_CONTAIN_FORK 1
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#endif

snow_contain_def snow_contain_def_default(void)
{
    snow_contain_def def;
    memset(&def, 0, sizeof def);
    def.cookie = SNOW_COOKIE;
    return def;
}

int snow_contain_available(void)
{
    return SNOW_CONTAIN_FORK;
}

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

#if SNOW_CONTAIN_FORK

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

static int write_all(int fd, const void *data, size_t size)
{
    const char *p = data;
    while (size > 0) {
        ssize_t w = write(fd, p, size);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        p += w;
        size -= (size_t)w;
    }
    return 0;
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
    /* g is not freed: _exit returns every page at once. */
    const char *msg = rc == SNOW_OK ? "" : snow_last_error();
    size_t n = strlen(msg);
    if (n > MESSAGE_MAX) n = MESSAGE_MAX;
    record rec = {RECORD_MAGIC, (int32_t)rc, (uint32_t)n};
    int bad = write_all(fd, &rec, sizeof rec) != 0 || write_all(fd, msg, n) != 0;
    _exit(bad ? 1 : 0);
}

static double now_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Reads the child's record until EOF or the deadline. Returns the bytes read
 * into buf, or -1 when the deadline passed first. */
static long read_until(int fd, char *buf, size_t size, double deadline)
{
    size_t got = 0;
    for (;;) {
        double left = deadline - now_seconds();
        if (left <= 0) return -1;
        struct pollfd p = {fd, POLLIN, 0};
        int ready = poll(&p, 1, left > 1e6 ? 1000000000 : (int)ceil(left * 1000.0));
        if (ready < 0 && errno == EINTR) continue;
        if (ready < 0) return (long)got; /* cannot wait: judge what came */
        if (ready == 0) return -1;
        char scratch[256];
        char *into = got < size ? buf + got : scratch;
        size_t room = got < size ? size - got : sizeof scratch;
        ssize_t r = read(fd, into, room);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return (long)got; /* EOF: the child exited or died */
        if (into == buf + got) got += (size_t)r;
    }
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

/* The verdict on a child that sent no complete record. */
static snow_status child_died(int wstatus, double seconds, long long as_budget)
{
    unsigned maj = 0, min = 0, rel = 0;
    H5get_libversion(&maj, &min, &rel);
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

/* Runs the child and turns its end into a status; SNOW_OK: it loaded. */
static snow_status contained_check(const char *path, const snow_load_def *def, double seconds,
                                   long long budget)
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
    char buf[sizeof(record) + MESSAGE_MAX + 1];
    long got = read_until(fds[0], buf, sizeof buf - 1, now_seconds() + seconds);
    close(fds[0]);
    int timed_out = got < 0;
    if (timed_out) kill(pid, SIGKILL);
    int wstatus;
    reap(pid, &wstatus);
    if (timed_out)
        return snow_fail(SNOW_ERR_LIMIT, "reading it took more than %.3g s (snow_contain_def.max_seconds); "
                         "the file is damaged or hostile, or larger than the limit allows", seconds);
    record rec;
    if (got >= (long)sizeof rec) memcpy(&rec, buf, sizeof rec);
    int complete = got >= (long)sizeof rec && rec.magic == RECORD_MAGIC && rec.length <= MESSAGE_MAX &&
                   (size_t)got == sizeof rec + rec.length;
    /* A complete record from a child that then died (a report at exit) still counts as a crash. */
    if (!complete || (wstatus != 0 && !(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0)))
        return child_died(wstatus, seconds, budget);
    if (rec.status == SNOW_OK) return SNOW_OK;
    buf[sizeof rec + rec.length] = '\0';
    const char *msg = buf + sizeof rec;
    if (rec.status == SNOW_ERR_NOMEM && as_limit > 0)
        return snow_fail(SNOW_ERR_LIMIT, "%s (in the contained load, limited to %lld MiB: "
                         "snow_contain_def.max_bytes)", msg, budget / 1048576);
    return snow_fail((snow_status)rec.status, "%s", msg);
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
        SNOW_CHECK_DEF(contain, "snow_contain_def");
        c = *contain;
    }
    SNOW_RETURN_IF(!(c.max_seconds >= 0 && c.max_seconds <= 1e9), SNOW_ERR_ARGUMENT,
                   "snow_contain_def.max_seconds = %g must be in 0..1e9 (0: automatic)", c.max_seconds);
    SNOW_RETURN_IF(c.max_bytes < 0, SNOW_ERR_ARGUMENT,
                   "snow_contain_def.max_bytes = %lld must be >= 0 (0: automatic)", (long long)c.max_bytes);
#if SNOW_CONTAIN_FORK
    /* Arguments and files the child would refuse anyway are refused here,
     * without a process: snow_grid_load's own checks come first there. */
    struct stat st;
    if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
        double seconds = c.max_seconds > 0 ? c.max_seconds : auto_seconds((long long)st.st_size);
        long long budget = c.max_bytes > 0 ? (long long)c.max_bytes : auto_bytes((long long)st.st_size, &d);
        snow_status rc = contained_check(path, &d, seconds, budget);
        if (rc != SNOW_OK) {
            /* The child's own messages already start with the path. */
            if (strncmp(snow_last_error(), path, strlen(path)) != 0) snow_error_prefix("%s", path);
            return rc;
        }
    }
#endif
    return snow_grid_load(path, &d, out);
}
